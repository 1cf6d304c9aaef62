"""Side-slip compensation: the attitude γ0 that cancels side slip, and the slope–attitude curve.

The thesis (§4.3) turns the rover's nose up-slope by γ0 so that, driving straight with constant
wheel rates, it moves along the horizontal axis x_h. Here γ0 is solved per slope with a bracketed
root finder (Brent) on the side slip over a traverse of given length along x_h. The heading of an
open-loop rover creeps slowly down-slope (docs/compensation.md), so its lateral velocity is not exactly steady;
zero *net* side slip over the traverse is the well-defined target, and the verification run
reports it in the thesis's metric (side slip / distance) together with the largest lateral
deviation on the way.

Three ways of reaching γ0 are simulated: placed at γ0 by hand (the thesis), a spot turn on the
slope from γ = 0 (left and right wheels at opposite rates; the turn itself drifts down-slope, so
γ0 is solved again with the turn included), and a skid-steered turn (same direction, different
rates). The continuous alternative, heading hold during the traverse, is run for comparison.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ._io import write_json_atomic
from .errors import MoonrakerError, check_range
from .figures import pyplot, save_png
from .sim import RunConfig, down_slope, prepare, side_slip_at, simulate
from .units import radians_notice

MANOEUVRES = ("placed", "spot", "skid")


class NotTraversable(Exception):
    """The rover cannot make the traverse (slides away, stalls, sinks, tips over)."""


@dataclass
class AttitudeSolution:
    slope_deg: float
    manoeuvre: str
    status: str                    # solved | not_traversable | not_converged
    gamma0_deg: float | None = None
    iterations: int = 0
    wall_s: float = 0.0
    residual_side_slip_m: float | None = None
    residual_side_slip_pct: float | None = None
    max_deviation_m: float | None = None
    time_s: float | None = None
    energy_J: float | None = None
    reason: str = ""
    history: list = field(default_factory=list)  # [(γ [deg], side slip [m])]

    def to_dict(self):
        return dataclasses.asdict(self)


def _heading(nose_up_deg, direction):
    """Heading for a nose-up angle: γ for the +x_h traverse, 180° − γ for the −x_h one."""
    return nose_up_deg if direction > 0 else (180.0 - nose_up_deg if nose_up_deg >= 0 else -180.0 - nose_up_deg)


def traverse(base: RunConfig, slope_deg, nose_up_deg, *, manoeuvre="placed", distance=2.0, direction=1,
             hold=False, table=None):
    """One traverse of ``distance`` along x_h; returns (net side slip [m], result)."""
    speed = base.speed
    target = _heading(nose_up_deg, direction)
    kw = dict(slope_deg=slope_deg, stop_distance=distance,
              duration=3.0 * distance / speed + 60.0, heading_hold=hold)
    if hold:
        kw.update(heading_deg=_heading(0.0, direction), hold_heading_deg=target)
    elif manoeuvre == "placed":
        kw.update(heading_deg=target, turn="none")
    else:
        kw.update(heading_deg=_heading(0.0, direction), turn=manoeuvre, turn_to_deg=target)
    res = simulate(dataclasses.replace(base, **kw), table=table)
    s = res.summary
    if s["status"] != "ok" or abs(s["displacement_x_m"]) < distance - 1e-3:
        why = s["status"] if s["status"] != "ok" else f"did not reach {distance} m in {kw['duration']:.0f} s"
        raise NotTraversable(f"{why} at heading {target:.2f} deg")
    return side_slip_at(res, distance), res  # down-slope positive, on either sign of slope


def solve_attitude(slope_deg, base: RunConfig | None = None, *, manoeuvre="placed", distance=2.0,
                   tol_deg=0.01, direction=1, guess_deg=None, table=None, progress=None) -> AttitudeSolution:
    """γ0 (nose up-slope, degrees) with zero net side slip over ``distance`` along x_h.

    Like the thesis, the first guess is the drift angle of the γ = 0 run (or ``guess_deg``);
    then the root is bracketed and refined with Brent's method to ``tol_deg``.
    """
    base = base or RunConfig()
    if manoeuvre not in MANOEUVRES:
        raise MoonrakerError(f"manoeuvre {manoeuvre!r} is not valid; valid: {', '.join(MANOEUVRES)}")
    check_range("tolerance", tol_deg, 1e-4, 0.05, unit="deg")
    check_range("distance", distance, 0.1, 100.0, unit="m")
    t0 = time.perf_counter()
    sol = AttitudeSolution(slope_deg=slope_deg, manoeuvre=manoeuvre, status="solved")
    cache = {}

    def f(u):
        u = float(u)
        if u not in cache:
            cache[u] = traverse(base, slope_deg, u, manoeuvre=manoeuvre, distance=distance, direction=direction,
                                table=table)
            sol.history.append((u, cache[u][0]))
            if progress:
                progress(f"slope {slope_deg:g} deg, {manoeuvre}: gamma {u:.3f} deg -> side slip {cache[u][0]:+.4f} m")
        return cache[u][0]

    # the search runs in v = γ · sign(α): the nose turned up-slope, so that on either sign of slope
    # the down-slope side slip F(v) starts positive and falls as v grows
    sgn = down_slope(dataclasses.replace(base, slope_deg=slope_deg))

    def F(v):
        return f(sgn * v if v else 0.0)

    try:
        try:
            f0 = F(0.0)
        except NotTraversable as e0:
            # the γ = 0 run does not get across (on a steep slope it slides away): a nose-up
            # heading may; the first one that does starts the bracket
            lo, f_lo, over = _first_traversable(F, str(e0))
            try:
                root = sgn * (brentq(F, lo, over, xtol=tol_deg, rtol=1e-12, maxiter=60) if over is not None
                              else _bracket_and_solve(F, lo, f_lo, lo + 5.0, tol_deg))
            except NotTraversable as e:
                raise NotTraversable(f"{e0}; from the nose-up heading {lo:g} deg on: {e}") from None
        else:
            if abs(f0) < 1e-6 * distance:  # flat ground (or no drift): γ0 = 0
                root = 0.0
            else:
                drift = math.degrees(math.atan2(f0, distance))
                v1 = sgn * guess_deg if guess_deg is not None else drift
                root = sgn * _bracket_and_solve(F, 0.0, f0, v1, tol_deg)
    except NotTraversable as e:
        sol.status, sol.reason = "not_traversable", str(e)
        sol.iterations, sol.wall_s = len(cache), time.perf_counter() - t0
        return sol
    except RuntimeError as e:  # brentq did not converge
        sol.status, sol.reason = "not_converged", str(e)
        sol.iterations, sol.wall_s = len(cache), time.perf_counter() - t0
        return sol
    sol.iterations = len(cache)
    sol.gamma0_deg = float(root)
    # verification run at γ0 (a fresh run; cached only if the root finder evaluated exactly γ0)
    side, res = traverse(base, slope_deg, root, manoeuvre=manoeuvre, distance=distance, direction=direction,
                         table=table)
    _fill_run(sol, side, res, distance)
    sol.wall_s = time.perf_counter() - t0
    return sol


def _first_traversable(F, why0, step_deg=5.0, max_deg=75.0):
    """(v, F(v), v_over) for the first nose-up angle v, in ``step_deg`` steps, whose run gets across
    with its side slip F (down-slope positive) still down-slope; v_over is None, or a nose-up angle
    known to over-compensate (the root lies between). Between the last angle that fails and an
    over-compensating one the gap is searched in 1° steps."""
    failed = 0.0
    k = 1
    while k * step_deg <= max_deg + 1e-9:
        v = k * step_deg
        try:
            fv = F(v)
        except NotTraversable:
            failed, k = v, k + 1
            continue
        if fv > 0.0:  # still down-slope: the root lies further nose-up
            return v, fv, None
        # over-compensated already: a heading in (failed, v) may get across short of the root
        for w in np.arange(failed + 1.0, v, 1.0):
            try:
                fw = F(float(w))
            except NotTraversable:
                continue
            if fw > 0.0:
                return float(w), fw, v
        raise NotTraversable(f"{why0}; nose-up headings up to {failed:g} deg do not get across and from "
                             f"{v:g} deg on they drift up-slope: no heading cancels the side slip")
    raise NotTraversable(f"{why0}; no nose-up heading up to {max_deg:g} deg gets across either")


def _bracket_and_solve(f, lo, f_lo, u1, tol_deg):
    """Step from (lo, f(lo)) toward ``u1`` and past the root (secant, 20 % beyond, at most 20° a
    step) until the side slip changes sign, then Brent's method on the bracket."""
    f_start = f_lo
    hi = u1
    f_hi = f(hi)
    n = 0
    sgn = math.copysign(1.0, u1 - lo)
    while f_hi * f_start > 0.0:
        n += 1
        if n > 10 or abs(hi) > 75.0:
            raise NotTraversable(f"no heading up to {hi:.0f} deg cancels the side slip")
        slope = (f_hi - f_lo) / (hi - lo) if hi != lo else 0.0
        secant = -f_hi / slope if slope * f_start * sgn < 0.0 else 5.0
        step = sgn * min(max(abs(1.2 * secant), 0.05), 20.0)
        lo, f_lo, hi = hi, f_hi, hi + step
        f_hi = f(hi)
    a, b = sorted((lo, hi))
    return brentq(f, a, b, xtol=tol_deg, rtol=1e-12, maxiter=60)


def _fill_run(sol, side, res, distance):
    y = res.column("y_m")
    sol.residual_side_slip_m = float(side)
    sol.residual_side_slip_pct = float(100.0 * abs(side) / distance)
    sol.max_deviation_m = float(np.max(np.abs(y - y[0])))
    sol.time_s = float(res.summary["duration_s"])
    sol.energy_J = float(res.summary["energy_J"])


def heading_hold_run(slope_deg, gamma0_deg, base, *, distance=2.0, direction=1, table=None) -> AttitudeSolution:
    """The continuous alternative: start at γ = 0 and hold the heading γ0 while driving."""
    sol = AttitudeSolution(slope_deg=slope_deg, manoeuvre="heading_hold", status="solved", gamma0_deg=gamma0_deg)
    t0 = time.perf_counter()
    try:
        side, res = traverse(base, slope_deg, gamma0_deg, distance=distance, direction=direction, hold=True,
                             table=table)
    except NotTraversable as e:
        sol.status, sol.reason = "not_traversable", str(e)
        return sol
    _fill_run(sol, side, res, distance)
    sol.iterations = 1
    sol.wall_s = time.perf_counter() - t0
    return sol


# --- the slope–attitude curve ------------------------------------------------------------------
CURVE_FORM = "gamma0_deg = sign(alpha) * sum_k c_k |tan(alpha)|^k, k = 1, 2, ..."


@dataclass
class SlopeAttitudeCurve:
    r"""γ0(α) as a power series in |tan α|, odd-extended: :math:`\gamma_0 = \operatorname{sign}\alpha
    \sum_{k\ge1} c_k |\tan\alpha|^k` [deg].

    Why this form: the lateral load a wheel must carry is m g sin α against a normal load
    m g cos α, so the demand is tan α, and the first term (γ0 ∝ tan α) is the linear response
    of small slopes. The side-wall (bulldozing) force grows with |sin β|, so the side force
    has a β|β| part and γ0 is not an analytic (odd-power) function of tan α: the even powers
    of |tan α| are needed. Measured on the default traverse (slopes 2.5–20° in 2.5° steps):
    three terms fitted to 5, 10, 15, 20° are within 0.03° of every solution, where an odd
    polynomial in tan α needs four terms (an interpolant) and is 0.09° off in between.
    The sign factor keeps γ0(−α) = −γ0(α) and γ0(0) = 0.

    Degree: the smallest whose largest residual is within three solver tolerances (each
    solution is only known to the tolerance); a curve through as many solutions as terms
    (no residual degrees of freedom) is flagged as an interpolant.
    """

    coefficients: list
    alpha_max_deg: float
    max_error_deg: float
    slopes_deg: list
    gamma0_deg: list
    tolerance_deg: float
    interpolant: bool = False
    form: str = CURVE_FORM
    alpha_min_deg: float = 0.0  # below it (but not at 0, where γ0 = 0) the curve is not backed by solutions

    def __call__(self, alpha_deg):
        a = np.asarray(alpha_deg, dtype=float)
        if not np.all(np.isfinite(a)):
            raise MoonrakerError("slope must be finite")
        if np.any(np.abs(a) > self.alpha_max_deg + 1e-9):
            bad = a[np.abs(a) > self.alpha_max_deg + 1e-9].ravel()[0]
            raise MoonrakerError(f"slope = {bad:g} deg is outside the curve's range [-{self.alpha_max_deg:g}, "
                                 f"{self.alpha_max_deg:g}] deg; the curve does not extrapolate")
        gap = (np.abs(a) < self.alpha_min_deg - 1e-9) & (a != 0.0)
        if np.any(gap):
            solved = np.unique(np.abs(np.asarray(self.slopes_deg, float)))
            why = ("the only slope solved" if np.count_nonzero(solved) == 1 else
                   "further from 0 than the solved slopes are apart")
            raise MoonrakerError(f"slope = {a[gap].ravel()[0]:g} deg is below the smallest solved slope "
                                 f"{self.alpha_min_deg:g} deg, {why}: the curve is not backed there (solve smaller "
                                 "slopes with compensate)")
        out = _curve_basis(np.tan(np.radians(a)), len(self.coefficients)) @ np.asarray(self.coefficients, float)
        return float(out) if np.ndim(out) == 0 else out

    def to_json(self) -> dict:
        return {"form": self.form, "coefficients": self.coefficients, "alpha_range_deg": [-self.alpha_max_deg,
                self.alpha_max_deg], "max_error_deg": self.max_error_deg, "tolerance_deg": self.tolerance_deg,
                "interpolant": self.interpolant, "slopes_deg": self.slopes_deg, "gamma0_deg": self.gamma0_deg,
                "alpha_min_deg": self.alpha_min_deg}

    @classmethod
    def from_json(cls, d) -> "SlopeAttitudeCurve":
        if not isinstance(d, dict):
            raise MoonrakerError(f"not a slope-attitude curve file (a JSON object is needed, got {type(d).__name__})")
        if d.get("form") != CURVE_FORM:
            raise MoonrakerError(f"not a slope-attitude curve of this version (form {d.get('form')!r}; expected "
                                 f"{CURVE_FORM!r}); solve it again with `moonraker compensate --curve-out`")
        try:
            c = cls(coefficients=[float(x) for x in d["coefficients"]], alpha_max_deg=float(d["alpha_range_deg"][1]),
                    max_error_deg=float(d["max_error_deg"]), slopes_deg=[float(x) for x in d["slopes_deg"]],
                    gamma0_deg=[float(x) for x in d["gamma0_deg"]], tolerance_deg=float(d["tolerance_deg"]),
                    interpolant=bool(d.get("interpolant", False)), alpha_min_deg=float(d.get("alpha_min_deg", 0.0)))
        except (KeyError, TypeError, IndexError, ValueError) as e:
            what = (f"it has no {e.args[0]!r}" if isinstance(e, KeyError) else
                    "alpha_range_deg must be a list of two numbers" if isinstance(e, IndexError) else
                    "coefficients, slopes_deg and gamma0_deg must be lists of numbers, the others numbers")
            raise MoonrakerError(f"not a slope-attitude curve file: {what}") from None
        if not c.coefficients or not all(math.isfinite(x) for x in [*c.coefficients, c.alpha_max_deg]) \
                or not 0 < c.alpha_max_deg < 90:
            raise MoonrakerError("not a slope-attitude curve file: coefficients and range must be finite, "
                                 "the range inside (0, 90) deg")
        lo = float(d["alpha_range_deg"][0])
        if lo != -c.alpha_max_deg:
            raise MoonrakerError(f"not a slope-attitude curve file: alpha_range_deg [{lo:g}, {c.alpha_max_deg:g}] "
                                 "must be symmetric (the curve is odd in the slope)")
        if len(c.slopes_deg) != len(c.gamma0_deg) or not all(
                math.isfinite(x) for x in [*c.slopes_deg, *c.gamma0_deg, c.max_error_deg, c.tolerance_deg]):
            raise MoonrakerError("not a slope-attitude curve file: slopes_deg and gamma0_deg must be finite and of "
                                 "the same length, max_error_deg and tolerance_deg finite")
        return c

    @classmethod
    def load(cls, path) -> "SlopeAttitudeCurve":
        try:
            with open(path, encoding="utf-8") as f:
                d = json.load(f)
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
            raise MoonrakerError(f"cannot read the curve file {path}: {e}") from None
        if isinstance(d, dict) and "curve" in d and "form" not in d:
            if not isinstance(d["curve"], dict):
                raise MoonrakerError(f"{path}: this compensate result holds no curve (no non-zero slope was solved)")
            d = d["curve"]
        try:
            return cls.from_json(d)
        except MoonrakerError as e:
            raise MoonrakerError(f"{path}: {e}") from None


def attitude_at(curve_file, slope_deg) -> dict:
    """γ0 at ``slope_deg`` from a curve file, as ``moonraker attitude`` reports it (with a note
    when the curve is an exact interpolant, which says nothing of its error between slopes)."""
    curve = SlopeAttitudeCurve.load(curve_file)
    g = curve(check_range("--slope", slope_deg, -90.0, 90.0, unit="deg", lo_open=True, hi_open=True))
    note = ("the curve is an exact interpolant of its solved slopes: no error estimate between them"
            if curve.interpolant else None)
    return {"slope_deg": slope_deg, "gamma0_deg": g, "curve": curve_file, "warning": note}


def attitude_lines(result: dict) -> list[str]:
    """:func:`attitude_at`'s result in words (one line)."""
    note = result["warning"]
    return [f"gamma0({result['slope_deg']:g} deg) = {result['gamma0_deg']:.3f} deg (nose up-slope)"
            + (f"; note: {note}" if note else "")]


def _curve_basis(t, m):
    """Columns sign(t)|t|^k, k = 1..m (the curve's basis)."""
    t = np.asarray(t, dtype=float)
    return np.stack([t * np.abs(t) ** (k - 1) for k in range(1, m + 1)], axis=-1)


def fit_curve(slopes_deg, gamma0_deg, tol_deg) -> SlopeAttitudeCurve:
    """Least-squares fit of the curve form, smallest degree within 3 × ``tol_deg`` (see the class)."""
    a = np.asarray(slopes_deg, dtype=float)
    g = np.asarray(gamma0_deg, dtype=float)
    if a.size == 0 or not np.any(a != 0):
        raise MoonrakerError("the curve needs at least one solved non-zero slope")
    t = np.tan(np.radians(a))
    n_max = int(np.count_nonzero(np.unique(np.abs(a))))
    for m in range(1, n_max + 1):
        A = _curve_basis(t, m)
        c, *_ = np.linalg.lstsq(A, g, rcond=None)
        err = float(np.max(np.abs(A @ c - g)))
        if err <= 3.0 * tol_deg:
            break
    return SlopeAttitudeCurve(coefficients=[float(x) for x in c], alpha_max_deg=float(np.max(np.abs(a))),
                              max_error_deg=err, slopes_deg=a.tolist(), gamma0_deg=g.tolist(),
                              tolerance_deg=tol_deg, interpolant=m >= n_max, alpha_min_deg=_backed_from(a))


def _backed_from(slopes_deg) -> float:
    """The smallest |α| the curve is backed by solutions from: 0 (γ0(0) = 0 anchors it) when the
    smallest solved |α| is no further from 0 than the solved slopes are apart, else that slope
    (30° and 35° solved say nothing reliable about 10°)."""
    s = np.unique(np.abs(np.asarray(slopes_deg, dtype=float)))
    s = s[s > 0]
    if s.size == 0:
        return 0.0
    if s.size == 1:
        return float(s[0])
    return 0.0 if s[0] <= float(np.max(np.diff(s))) + 1e-9 else float(s[0])


# --- the whole procedure ------------------------------------------------------------------------
def check_slopes(slopes_deg, text=None) -> None:
    """Each slope once (a slope solved twice is a mistake), and a notice where they all look like
    radians; ``text``: the slopes as the user wrote them."""
    dup = next((a for i, a in enumerate(slopes_deg) if a in slopes_deg[:i]), None)
    if dup is not None:
        text = ",".join(f"{a:g}" for a in slopes_deg) if text is None else text
        raise MoonrakerError(f"--slopes {text}: {dup:g} is given twice")
    radians_notice("--slopes", slopes_deg)


def check_curve_slopes(slopes_deg) -> None:
    """A slope–attitude curve (``--curve-out``) needs a non-zero slope among those to solve."""
    if not any(a != 0 for a in slopes_deg):
        raise MoonrakerError("--curve-out: a slope-attitude curve needs at least one non-zero slope in --slopes")


def compensate(slopes_deg, base: RunConfig | None = None, *, distance=2.0, tol_deg=0.01, direction=1,
               manoeuvres=True, progress=None) -> dict:
    """Solve γ0 for every slope, fit the curve, and compare the ways to reach γ0."""
    base = (base or RunConfig()).validate()
    if not slopes_deg:
        raise MoonrakerError("--slopes: give at least one slope")
    for a in slopes_deg:
        check_range("--slopes", a, -60.0, 60.0, unit="deg")
    check_slopes(list(slopes_deg))
    t0 = time.perf_counter()
    _, model, table, _ = prepare(base, progress=bool(progress))
    say = progress or (lambda msg: None)
    rows = []
    for a in slopes_deg:
        placed = solve_attitude(a, base, distance=distance, tol_deg=tol_deg, direction=direction, table=table,
                                progress=progress)
        row = {"slope_deg": a, "placed": placed.to_dict()}
        say(f"slope {a:g} deg: " + (f"gamma0 = {placed.gamma0_deg:.3f} deg ({placed.iterations} runs)"
                                    if placed.status == "solved" else f"{placed.status} ({placed.reason})"))
        if manoeuvres and placed.status == "solved" and placed.gamma0_deg != 0.0:
            naive = AttitudeSolution(slope_deg=a, manoeuvre="spot_uncorrected", status="solved",
                                     gamma0_deg=placed.gamma0_deg)
            try:
                side, res = traverse(base, a, placed.gamma0_deg, manoeuvre="spot", distance=distance,
                                     direction=direction, table=table)
                _fill_run(naive, side, res, distance)
            except NotTraversable as e:
                naive.status, naive.reason = "not_traversable", str(e)
            row["spot_uncorrected"] = naive.to_dict()
            for man in ("spot", "skid"):
                row[man] = solve_attitude(a, base, manoeuvre=man, distance=distance, tol_deg=tol_deg,
                                          direction=direction, guess_deg=placed.gamma0_deg, table=table,
                                          progress=progress).to_dict()
            row["heading_hold"] = heading_hold_run(a, placed.gamma0_deg, base, distance=distance,
                                                   direction=direction, table=table).to_dict()
        rows.append(row)
    solved = [r for r in rows if r["placed"]["status"] == "solved"]
    curve = fit_curve([r["slope_deg"] for r in solved], [r["placed"]["gamma0_deg"] for r in solved],
                      tol_deg) if any(r["slope_deg"] != 0 for r in solved) else None
    return {
        "slopes_deg": [r["slope_deg"] for r in rows],
        "gamma0_deg": [r["placed"]["gamma0_deg"] for r in rows],
        "status": [r["placed"]["status"] for r in rows],
        "residual_side_slip_pct": [r["placed"]["residual_side_slip_pct"] for r in rows],
        "iterations": [r["placed"]["iterations"] for r in rows],
        "curve": curve.to_json() if curve else None,
        "distance_m": distance, "tolerance_deg": tol_deg, "speed_m_s": base.speed,
        "direction": direction, "soil": model.soil.name, "wheel": model.wheel.name,
        "options": model.options, "table_id": table.table_id if table else None,
        "per_slope": rows, "wall_s": time.perf_counter() - t0,
    }


def plot(result: dict, path) -> str:
    """Figure 66 of the thesis: γ0 against slope, the fitted curve, and the manoeuvre solutions."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    rows = [r for r in result["per_slope"] if r["placed"]["status"] == "solved"]
    a = [r["slope_deg"] for r in rows]
    ax.plot(a, [r["placed"]["gamma0_deg"] for r in rows], "o", label="γ0, placed at γ0 (thesis)")
    for man, mk in (("spot", "s"), ("skid", "^")):
        pts = [(r["slope_deg"], r[man]["gamma0_deg"]) for r in rows if r.get(man, {}).get("status") == "solved"]
        if pts:
            ax.plot(*zip(*pts), mk, mfc="none", label=f"γ0 with a {man} turn from γ = 0")
    if result["curve"]:
        c = SlopeAttitudeCurve.from_json(result["curve"])
        x = np.linspace(0.0 if min(a) >= 0 else -c.alpha_max_deg, c.alpha_max_deg, 200)
        backed = np.abs(x) >= c.alpha_min_deg
        y = np.full_like(x, np.nan)  # drawn only where solutions back it
        y[backed] = c(x[backed])
        ax.plot(x, y, "-", lw=1.2, label=f"curve, power series in |tan α| ({len(c.coefficients)} terms)")
    bad = [r["slope_deg"] for r in result["per_slope"] if r["placed"]["status"] != "solved"]
    for b in bad:
        ax.axvline(b, color="r", ls=":", lw=1)
    ax.set_xlabel("slope α [deg]")
    ax.set_ylabel("initial attitude γ0 (nose up-slope) [deg]")
    ax.set_title(f"Slope–attitude correlation ({result['soil']}, {result['wheel']}, "
                 f"{result['speed_m_s']} m/s, {result['distance_m']} m)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_png(fig, path)


def save(result: dict, path) -> str:
    write_json_atomic(path, result)
    return str(path)


# --- the result in words ------------------------------------------------------------------------
def summary_lines(result: dict) -> list[str]:
    """:func:`compensate`'s result as ``moonraker compensate`` prints it: a line per slope, the
    curve, the files written (``plot``, ``curve_file`` where the result has them) and the time."""
    r = result
    lines = [(f"slope-attitude solutions ({r['soil']}, {r['wheel']}, {r['speed_m_s']} m/s, "
              f"{r['distance_m']} m traverse, tolerance {r['tolerance_deg']} deg):")]
    lines += [_slope_line(row) for row in r["per_slope"]]
    if r["curve"]:
        lines.append(_curve_line(r["curve"]))
    lines += [f"  wrote {r[k]}" for k in ("plot", "curve_file") if k in r]
    lines.append(f"  wall {r['wall_s']:.1f} s")
    return lines


def _slope_line(row: dict) -> str:
    """One slope: γ0 placed by hand (and with a spot turn, where solved), or why not."""
    p = row["placed"]
    if p["status"] != "solved":
        return f"  {row['slope_deg']:6.2f} deg: {p['status']} ({p['reason']})"
    line = (f"  {row['slope_deg']:6.2f} deg: gamma0 = {p['gamma0_deg']:7.3f} deg, residual side slip "
            f"{p['residual_side_slip_pct']:.4f} % ({p['iterations']} runs)")
    if "spot" in row and row["spot"]["status"] == "solved":
        line += (f"; with a spot turn {row['spot']['gamma0_deg']:.3f} deg "
                 f"(uncorrected {row['spot_uncorrected']['residual_side_slip_pct']:.2f} %)")
    return line


def _curve_line(c: dict) -> str:
    """The fitted curve (its JSON form): coefficients, error, the slopes it is valid for."""
    fit = ("an exact interpolant of the solved slopes (no error estimate between them)" if c.get("interpolant")
           else f"max error {c['max_error_deg']:.2g} deg")
    return (f"  curve: {c['form']}; coefficients {['%.6g' % x for x in c['coefficients']]}, "
            f"{fit}, valid for " + (f"{c['alpha_min_deg']:g} <= |alpha| <= {c['alpha_range_deg'][1]:g} deg (and 0)"
                                    if c["alpha_min_deg"] > 0 else f"|alpha| <= {c['alpha_range_deg'][1]:g} deg"))
