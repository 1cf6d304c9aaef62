"""Synthetic datasets with a hidden effect, for testing the diagnosis blind.

``synth_one_wheel``, ``synth_traverse`` and ``synth_summary`` run the truth model — the starting parameter set with
one effect applied (a catalogue cause, or an effect outside the catalogue) — over a realistic
test plan, add measurement noise and write the dataset formats of :mod:`moonraker_mj.measured`.
Nothing in the written files names the effect; the caller keeps the truth.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ._io import atomic_path, check_output_dir, write_text_atomic
from .diagnose.catalogue import CATALOGUE, apply_causes, param_range, rig_of, sinkage_offset_of, wheel_of
from .diagnose.problems import options_for
from .errors import MoonrakerError, check_range
from .parameters import load_soil, load_wheel
from .sim import RunConfig, setup_overrides, simulate
from .terramechanics import WheelSoilModel
from .terramechanics.loading import rig_load_law

# effects outside the catalogue: constant offsets of the force sensor's two horizontal channels
# (the sinkage gauge's zero error is the catalogue's cause sinkage_offset)
OUTSIDE_EFFECTS = {"fx_offset": "N", "fy_offset": "N"}


def truth_of(soil_name, effect, magnitude, *, kind, wheel=None, load=None):
    """The truth soil and run overrides of ``effect`` at ``magnitude`` (display units), refusing
    an effect that would change nothing in data of this kind (it would be hidden nowhere)."""
    soil = load_soil(soil_name)
    if effect in (None, "none"):
        return soil, {}
    if effect in OUTSIDE_EFFECTS:
        if kind != "one_wheel":
            raise MoonrakerError(f"--effect {effect}: an outside effect for one-wheel data only")
        mags = np.atleast_1d(np.asarray(magnitude, dtype=float))
        if mags.size != 1 or not np.isfinite(mags[0]):
            raise MoonrakerError(f"--effect {effect}: give one finite magnitude [{OUTSIDE_EFFECTS[effect]}], "
                                 f"got {magnitude!r}")
        return soil, {}
    if effect not in CATALOGUE:
        raise MoonrakerError(f"--effect {effect!r}: not in the catalogue ({', '.join(CATALOGUE)}) nor one of "
                             f"{', '.join(OUTSIDE_EFFECTS)}")
    cause = CATALOGUE[effect]
    if kind not in cause.applies:
        raise MoonrakerError(f"--effect {effect}: it changes {' and '.join(cause.applies)} data only, not "
                             f"{kind.replace('_', '-')} data")
    if effect == "grouser_effectiveness" and wheel is not None and load_wheel(wheel).values.grouser_count == 0:
        raise MoonrakerError(f"--effect {effect}: the wheel {wheel!r} has no grousers; use --wheel pfm2")
    mags = np.atleast_1d(np.asarray(() if magnitude is None else magnitude, dtype=float))
    if not cause.params:  # a law switched on with its constants (the function's default 0 is no magnitude)
        if np.any(mags != 0.0):
            raise MoonrakerError(f"--effect {effect}: a law without a fitted parameter takes no --magnitude "
                                 f"(got {', '.join(f'{m:g}' for m in mags)})")
        return apply_causes(soil, [cause], {})
    if len(mags) != len(cause.params):
        raise MoonrakerError(f"--effect {effect}: give {len(cause.params)} magnitude(s) "
                             f"({', '.join(p.name for p in cause.params)})")
    values = {}
    for p, m in zip(cause.params, mags):
        x = m / p.display
        lo, hi = param_range(p, soil, load_wheel(wheel) if wheel is not None else None, load)
        if not lo <= x <= hi:
            unit = p.display_unit or p.unit
            of = f"soil {soil.name!r}" if cause.target == "soil" else f"wheel {wheel!r}" if cause.target == "wheel" \
                else cause.target
            raise MoonrakerError(f"--magnitude {m:g} for {p.name} is outside [{lo * p.display:g}, "
                                 f"{hi * p.display:g}]{'' if unit == '1' else ' ' + unit} ({of})")
        values[p.name] = x
    return apply_causes(soil, [cause], values)


SLIP_ANGLES_DEG = (0.0, 8.0, 16.0, 30.0)  # the default plan's slip angles


def _checked_angles(slip_angles_deg) -> list[float]:
    """The plan's slip angles [deg]: 1 to 12 different ones in [0, 90] (at 90° the wheel slides along
    its axle, a sled whatever its slip: the effect sideways_ploughing needs it)."""
    try:
        angles = [float(a) for a in np.atleast_1d(np.asarray(slip_angles_deg, dtype=float))]
    except (TypeError, ValueError):
        raise MoonrakerError(f"--slip-angles {slip_angles_deg!r}: give numbers in degrees") from None
    for a in angles:
        check_range("--slip-angles", a, 0.0, 90.0, unit="deg")
    if not 1 <= len(angles) <= 12 or len(set(angles)) != len(angles):
        raise MoonrakerError(f"--slip-angles {', '.join(f'{a:g}' for a in angles)}: give 1 to 12 different angles")
    return angles


def _truth_at(soil, soil_t, run_t, w, S, B, W, V):
    """The truth model (``soil_t``, run overrides ``run_t``; options of the set ``soil``) at the
    plan's rows: slip S, slip angle B, load W, travel speed V. Returns (its result, the true load):
    with a wrong wheel radius, width or slip radius the model's wheel is the true one (the slip
    written is referred to the file's wheel), with the rig's load law the load is the rig's at the
    sinkage it causes, with a speed dependence or a slip radius the velocity form is used."""
    # the wheel is not the one the file describes (its slip is right): radius, width, slip radius
    m = WheelSoilModel(soil_t, wheel_of(w, run_t), _options(soil))
    ref = m.slip_radius / run_t.get("slip_radius_scale", 1.0)  # the radius the written slip refers to
    rig = rig_of(run_t)  # the true load is the rig's, at the sinkage it causes
    k_rig = 0.0
    if rig is not None:
        W, k_rig = np.full(S.shape, rig[0]), rig[1]
    if soil_t.values.k_speed != 0.0 or ref != m.slip_radius:
        vx, vy = V * np.cos(B), V * np.sin(B)
        om = np.where(S >= 0, vx / (ref * np.maximum(1 - S, 1e-9)), vx * (1 + S) / ref)
        res = m.at_velocity(vx, vy, om, W=W, load_stiffness=k_rig)[0]
    else:
        res = m.at_load(S, B, W, load_stiffness=k_rig)
    if rig is not None:
        W = rig_load_law(res.sinkage_m, *rig)
    return res, W


RIG_LOAD_NOISE = 0.05  # the load reading's noise, as a share of the load, where the rig's load law is hidden
PLAN_LOAD_N = 16.985  # the one-wheel plan's middle load: a quarter of Moonraker's 6.928 kg, as in the spec


def synth_one_wheel(out, *, effect=None, magnitude=0.0, soil="toyoura", wheel="pfm2-smooth", seed=0,
                    noise=0.02, sinkage_noise=5e-4, load=PLAN_LOAD_N, slip_angles_deg=SLIP_ANGLES_DEG,
                    load_noise=None, info=None) -> Path:
    """Write ``out.csv`` + ``out.toml``: 8 slips × the slip angles (default 0, 8, 16, 30°) × 3
    loads, two travel speeds. ``load_noise`` (a share of the load; default 0 for every effect; the
    effect ``rig_load`` needs it, e.g. :data:`RIG_LOAD_NOISE`) adds noise to the written load and writes
    its SD (``load_N_sd``): the truth carries the true load. Under ``rig_load`` the true load is
    the rig's (:func:`moonraker_mj.terramechanics.loading.rig_load_law`) at the sinkage it causes, in place of
    the plan's three load levels, and only the noisy reading shows it."""
    check_range("--noise", noise, 0.0, 0.5)
    check_range("sinkage_noise", sinkage_noise, 0.0, 0.05, unit="m")
    # one default for every effect: a default that depended on the effect would name it, by the
    # load_N_sd column it adds
    load_noise = 0.0 if load_noise is None else load_noise
    check_range("--load-noise", load_noise, 0.0, 0.5)
    if effect == "rig_load" and load_noise == 0.0:
        raise MoonrakerError(f"--effect rig_load: give --load-noise > 0, e.g. {RIG_LOAD_NOISE:g} (with an exact load "
                             "reading the rig's load law changes nothing the diagnosis could see; the default is 0 "
                             "for every effect, so that the written columns do not give the effect away)")
    angles = _checked_angles(slip_angles_deg)
    rng = np.random.default_rng(seed)
    soil_t, run_t = truth_of(soil, effect, magnitude, kind="one_wheel", wheel=wheel, load=load)
    w = load_wheel(wheel)
    s = np.array([-0.5, -0.2, 0.0, 0.1, 0.2, 0.35, 0.5, 0.7])
    b = np.radians(np.sort(angles))
    L = np.array([0.5, 1.0, 1.6]) * load
    S, B, W = (x.ravel() for x in np.meshgrid(s, b, L, indexing="ij"))
    V = np.where(np.arange(S.size) % 2 == 0, 0.02, 0.08)  # travel speeds [m/s]
    res, W = _truth_at(soil, soil_t, run_t, w, S, B, W, V)
    if np.any(res.status != 0):
        raise MoonrakerError("the truth model cannot carry some of the loads of the test plan")
    fx, fy, h = res.Fx.copy(), res.Fy.copy(), res.sinkage_m.copy()
    if effect == "fx_offset":
        fx = fx + float(np.atleast_1d(magnitude)[0])
    elif effect == "fy_offset":
        fy = fy + float(np.atleast_1d(magnitude)[0])
    h = h + sinkage_offset_of(run_t)  # the gauge's reading (cause sinkage_offset)
    sdF = noise * W
    cols = {
        "slip_ratio": S, "slip_angle_deg": np.degrees(B), "load_N": W, "travel_speed_m_s": V,
        "Fx_N": fx + rng.normal(0.0, sdF), "Fy_N": fy + rng.normal(0.0, sdF),
        "sinkage_m": h + rng.normal(0.0, sinkage_noise, h.size),
        "Fx_N_sd": sdF, "Fy_N_sd": sdF, "sinkage_m_sd": np.full_like(h, sinkage_noise),
    }
    if load_noise > 0.0:  # drawn after the others, so that the same seed keeps their noise
        read = np.maximum(W + rng.normal(0.0, load_noise * W), 1e-3 * W)
        # the stated SDs are the experimenter's, from the reading: they must not give the true load away
        cols.update({"load_N": read, "load_N_sd": load_noise * read, "Fx_N_sd": noise * read, "Fy_N_sd": noise * read})
    out = Path(out)
    if not out.name or out.name in (".", ".."):
        raise MoonrakerError(f"--out {str(out)!r}: give NAME (writes NAME.csv and NAME.toml)")
    check_output_dir(out.parent if str(out.parent) else Path("."), "--out")
    _write_csv(out.with_suffix(".csv"), cols)
    v = w.values
    toml = (f"[wheel]\nradius_m = {v.r!r}\nwidth_m = {v.b!r}\ngrouser_count = {v.grouser_count}\n"
            f"grouser_height_m = {v.grouser_height!r}\n\n[soil]\nset = \"{soil}\"\n\n"
            f"[source]\ntext = \"synthetic one-wheel data (moonraker synth, seed {seed})\"\n")
    write_text_atomic(out.with_suffix(".toml"), toml)
    if info is not None:  # how visible the effect is (for the caller to say, never in the files)
        info["effect_size"] = effect_size(soil, w, S, B, cols["load_N"], fx, fy, h, sdF, sinkage_noise)
    return out.with_suffix(".csv")


def effect_size(soil, wheel, S, B, W_read, fx, fy, h, sdF, sd_h) -> dict:
    """The hidden effect's size on the plan, against the data's own soil set at the loads the file
    states (what a diagnosis starts from): ``force_rms_sigma`` and ``sinkage_rms_sigma``, the RMS
    over the rows of truth − base model in units of the noise, and ``chi2``, the sum of their
    squares: what the effect adds to the base model's χ². A cause must lower χ² by about ln(n) + 10
    per parameter to be taken, so an effect much below some 30 is hard to find (rows the base model
    cannot carry are left out). None for noiseless data (``--noise 0``)."""
    base = WheelSoilModel(load_soil(soil), wheel, _options(soil)).at_load(S, B, W_read)
    ok = base.status == 0
    if not np.any(ok) or not (np.all(sdF > 0) and sd_h > 0):  # noiseless data: no σ to count in
        return {"force_rms_sigma": None, "sinkage_rms_sigma": None, "chi2": None}
    zf = np.concatenate([(fx - base.Fx)[ok] / sdF[ok], (fy - base.Fy)[ok] / sdF[ok]])
    zh = (h - base.sinkage_m)[ok] / sd_h
    return {"force_rms_sigma": float(np.sqrt(np.mean(zf ** 2))), "sinkage_rms_sigma": float(np.sqrt(np.mean(zh ** 2))),
            "chi2": float(np.sum(zf ** 2) + np.sum(zh ** 2))}


def _options(soil_name):
    """The model options the diagnosis of data on ``soil_name`` uses (what the set was made for)."""
    return options_for(load_soil(soil_name))


def _write_csv(path, cols: dict):
    names = list(cols)
    arr = np.column_stack([np.asarray(cols[k], float) for k in names])
    buf = io.StringIO()
    buf.write(",".join(names) + "\n")
    np.savetxt(buf, arr, delimiter=",", fmt="%.10g")
    with atomic_path(path, suffix=".csv") as tmp:
        tmp.write_text(buf.getvalue(), encoding="utf-8")


def synth_traverse(out_dir, *, effect=None, magnitude=0.0, soil="toyoura", rover="moonraker", seed=0,
                   position_noise=0.003, yaw_noise_deg=0.3, duration=30.0, hz=5.0,
                   runs=((10.0, 0.0, 0.03), (20.0, 0.0, 0.03), (10.0, 10.0, 0.06), (20.0, 10.0, 0.06)),
                   wheel_rates=False, rate_noise=0.005) -> Path:
    """Write a traverse dataset folder: four runs (slope, heading, speed) of ``duration`` s; with
    ``wheel_rates`` the truth's wheel rates too (``omega_<i>_rad_s``, noise ``rate_noise`` rad/s),
    as a rover's encoders would log them."""
    check_range("position_noise", position_noise, 0.0, 1.0, unit="m")
    check_range("yaw_noise_deg", yaw_noise_deg, 0.0, 30.0, unit="deg")
    check_range("rate_noise", rate_noise, 0.0, 1.0, unit="rad/s")
    rng = np.random.default_rng(seed)
    soil_t, run = truth_of(soil, effect, magnitude, kind="traverse")
    out = check_output_dir(out_dir, "--out")
    lines = ["[rover]", f'set = "{rover}"', "", "[soil]", f'set = "{soil}"', "", "[source]",
             f'text = "synthetic traverses (moonraker synth, seed {seed})"', ""]
    for k, (slope, heading, speed) in enumerate(runs, start=1):
        cfg = RunConfig(slope_deg=slope, heading_deg=heading, speed=speed, duration=duration, soil=soil_t,
                        rover=rover, record_hz=hz, **setup_overrides(run))
        res = simulate(cfg)
        if res.summary["status"] != "ok":
            raise MoonrakerError(f"truth run {k} ended {res.summary['status']}")
        n = len(res.data)
        cols = {"time_s": res.column("time_s"),
                "x_m": res.column("x_m") + rng.normal(0, position_noise, n),
                "y_m": res.column("y_m") + rng.normal(0, position_noise, n),
                "yaw_deg": np.degrees(np.unwrap(res.column("yaw_rad"))) + rng.normal(0, yaw_noise_deg, n)}
        if wheel_rates:  # an encoder logs the rate relative to the chassis: the spin less the pitch rate
            pitch = res.column("wy_rad_s")  # body-frame angular velocity about the axle direction
            for i in range(1, 5):
                cols[f"omega_{i}_rad_s"] = res.wheel("omega_rad_s", i) - pitch + rng.normal(0, rate_noise, n)
        fname = f"run{k}.csv"
        _write_csv(out / fname, cols)
        lines += ["[[run]]", f'file = "{fname}"', f"slope_deg = {slope!r}", f"heading_deg = {heading!r}",
                  f"speed_m_s = {speed!r}", ""]
    write_text_atomic(out / "manifest.toml", "\n".join(lines))
    return out


SUMMARY_RUNS = ((10.0, 0.0, 0.03, 60.0), (20.0, 0.0, 0.03, 60.0), (10.0, 10.0, 0.03, 60.0), (20.0, 15.0, 0.03, 60.0))


def synth_summary(out_dir, *, effect=None, magnitude=0.0, soil="toyoura", rover="moonraker", seed=0,
                  noise_pct=0.5, runs=SUMMARY_RUNS) -> Path:
    """Write a summary dataset folder (``manifest.toml`` + ``runs.csv``): each run (slope, heading,
    speed, duration) simulated with the truth, its side slip in % of the distance with Gaussian
    noise of ``noise_pct`` percentage points, written with that SD, as a paper's table of runs."""
    check_range("noise_pct", noise_pct, 0.0, 50.0, unit="%")
    rng = np.random.default_rng(seed)
    soil_t, run = truth_of(soil, effect, magnitude, kind="traverse")
    out = check_output_dir(out_dir, "--out")
    rows = ["run,slope_deg,heading_deg,speed_m_s,duration_s,side_slip_pct,side_slip_pct_sd"]
    for k, (slope, heading, speed, T) in enumerate(runs, start=1):
        res = simulate(RunConfig(slope_deg=slope, heading_deg=heading, speed=speed, duration=T, soil=soil_t,
                                 rover=rover, record_hz=10.0, **setup_overrides(run)))
        if res.summary["status"] != "ok":
            raise MoonrakerError(f"truth run {k} ended {res.summary['status']}")
        ss = 100.0 * res.summary["side_slip_ratio"] + rng.normal(0.0, noise_pct)
        rows.append(f"{k},{slope!r},{heading!r},{speed!r},{T!r},{ss:.4f},{max(noise_pct, 1e-3)!r}")
    write_text_atomic(out / "runs.csv", "\n".join(rows) + "\n")
    write_text_atomic(out / "manifest.toml", "\n".join([
        "[rover]", f'set = "{rover}"', "", "[soil]", f'set = "{soil}"', "", "[summary]", 'file = "runs.csv"', "",
        "[source]", f'text = "synthetic table of runs (moonraker synth --kind summary, seed {seed})"', ""]))
    return out


def default_magnitude(effect):
    """A clearly detectable but realistic magnitude per effect (display units)."""
    return {"cohesion": 800.0, "friction_angle": 33.0, "pressure_sinkage_modulus": 0.4, "sinkage_exponent": 1.45,
            "slip_sinkage": 0.6, "rig_load": (20.0, 0.15), "slip_angle_sinkage": 2.8, "sliding_sinkage": 2.7, "skid_sinkage": 1.2, "rim_friction": 28.0, "skid_bulldozing": 12.0, "side_wall_relief": 5.0,
            "side_face_shear": 1.0, "skid_side_wall": 1.0, "shear_softening": (0.6, 30.0), "sideways_ploughing": (), "shear_modulus": 2.5, "rear_ratio": 0.9, "max_stress_angle": (0.25, 0.3),
            "side_force_scale": 3.5, "grouser_effectiveness": 0.5, "speed_dependence": 0.2,
            "wheel_radius": 0.6, "wheel_width": 0.6, "slip_radius": 1.15, "rover_weight": 0.8, "slope_offset": 2.0, "heading_offset": 3.0, "wheel_speed_bias": 0.9,
            "sinkage_offset": 4.0, "fx_offset": 1.5, "fy_offset": 1.5}.get(effect, 0.0)


def truth_value(effect, magnitude, soil="toyoura"):
    """The truth of an effect as the diagnosis reports it: {param: value in display units}."""
    cause = CATALOGUE[effect]
    mags = np.atleast_1d(np.asarray(magnitude, float))
    return {p.name: float(m) for p, m in zip(cause.params, mags)}



VISIBLE_CHI2 = 30.0  # an effect adding less to the base model's χ² is hard to find (effect_size)


def warning_lines(effect, effect_size) -> list[str]:
    """The warning ``moonraker synth`` gives on stderr where the hidden ``effect`` adds less than
    VISIBLE_CHI2 to the base model's χ² (``effect_size``: :func:`effect_size`; None for traverses)."""
    size = effect_size
    if effect in (None, "none") or size is None or size["chi2"] is None or size["chi2"] >= VISIBLE_CHI2:
        return []
    more = PLAN_HINTS.get(effect, "a larger --magnitude, more slip angles (--slip-angles 0,15,30,45,60)")
    return [f"  warning: on this plan the hidden effect adds only {size['chi2']:.3g} to the base model's χ² "
            f"(forces {size['force_rms_sigma']:.2g} σ, sinkage {size['sinkage_rms_sigma']:.2g} σ RMS): a "
            f"diagnosis will hardly see it; {more}, less --noise or another --soil and --wheel show it more"]


# what shows an effect that the default hint (a larger magnitude, more slip angles) would not
PLAN_HINTS = {"sideways_ploughing": "a slip angle of 90° (--slip-angles 0,30,60,90: the law acts only on a wheel "
                                    "sliding along its axle)"}


def summary_lines(result: dict) -> list[str]:
    """The lines ``moonraker synth`` prints on stdout without ``--json``: ``result`` is what it
    prints with it (``path``, ``kind`` and, for one-wheel data, ``effect_size``)."""
    return [f"wrote {result['path']}"]
