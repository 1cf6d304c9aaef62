"""The catalogue of candidate causes: what each changes in a soil, a wheel or a run, and its domain.

A cause is a named model extension or parameter change with bounded parameters (:data:`CATALOGUE`);
:func:`apply_causes` turns fitted values into a soil set and run overrides, :func:`param_range`
narrows a parameter's bounds to what a soil (and wheel, and the data's load) allows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..parameters import ParameterSet
from ..parameters.schema import WheelParameters, field_specs
from ..terramechanics.grousers import grouser_effective_radius
from ..variants import SCALES, bounds, soil_variant, wheel_variant

DEG = math.pi / 180.0
# the wall movement over its height at which passive earth pressure is reached in a loose sand (0.01
# dense, 0.02 medium-dense; Clough & Duncan 1991, Foundation Engineering Handbook, ch. 6): the
# sideways-ploughing law's ε_p (soil passive_mobilisation)
PASSIVE_STRAIN_LOOSE_SAND = 0.04


@dataclass(frozen=True)
class Param:
    """A fitted quantity of a cause: SI value in [lo, hi]; ``log`` fits it on a log scale."""

    name: str
    unit: str
    lo: float
    hi: float
    log: bool = False
    display: float = 1.0        # factor to the unit shown to users (e.g. 1/DEG)
    display_unit: str = ""


@dataclass(frozen=True)
class Cause:
    """A candidate cause: what it changes (``target``: the soil set, the rover, the wheel or the
    test setup, as run overrides), through which parameters, and the data it ``applies`` to. A
    law without a free parameter is a cause with no ``params`` whose ``fixed`` soil values switch
    it on: the search weighs it by χ² alone (BIC adds nothing for it), and every held-out fold
    takes it as it is, learning nothing of it from the data held out."""

    name: str
    description: str
    params: tuple
    target: str                 # soil | rover | setup
    applies: tuple = ("one_wheel", "traverse")
    # soil values (name, SI) the cause sets, not fitted: a law switched on with its literature constants
    fixed: tuple = ()


CATALOGUE = {c.name: c for c in (
    Cause("cohesion", "soil cohesion c", (Param("c", "Pa", 0.0, 2.0e4),), "soil"),
    Cause("friction_angle", "internal friction angle φ (and Xc = 45° − φ/2)",
          (Param("phi", "rad", 15 * DEG, 55 * DEG, display=1 / DEG, display_unit="deg"),), "soil"),
    Cause("pressure_sinkage_modulus", "pressure–sinkage modulus (k'φ and k'c, or kφ and kc), as a factor",
          (Param("k_scale", "1", 0.02, 50.0, log=True),), "soil"),
    Cause("sinkage_exponent", "pressure–sinkage exponent n", (Param("n", "1", 0.3, 2.6),), "soil"),
    Cause("slip_sinkage", "slip-dependent sinkage: exponent n + n1 s_t, s_t the total slip (Ding et al. 2011)",
          (Param("n1", "1", -1.5, 3.0),), "soil"),
    Cause("slip_angle_sinkage", "slip-angle sinkage: exponent n + n_β (1 − cos β), or n_β (1 − w)(1 − cos β)^p "
          "under slip_angle_sinkage = rolling_sliding (p: slip_angle_power): a wheel travelling at a slip angle sinks deeper "
          "(empirical, CMU data)", (Param("n_beta", "1", -1.0, 3.0),), "soil"),
    Cause("shear_modulus", "shear deformation moduli kx, ky (or K), as a factor",
          (Param("kshear_scale", "1", 0.02, 50.0, log=True),), "soil"),
    Cause("shear_softening", "strain softening: the shear strength falls from its peak to a residual share K_r over "
          "a shear displacement j_s, as a factor on the Janosi–Hanamoto stress (a dense sand sheared far past its "
          "peak; Wong's hump; CMU data)",
          (Param("shear_residual_ratio", "1", 0.1, 1.0), Param("shear_softening_length", "m", 1e-3, 0.5, log=True,
                                                               display=1e3, display_unit="mm")), "soil",
          ("one_wheel",)),
    Cause("rim_friction", "rim–soil interface friction angle δ (a smooth rim slides on the sand below φ)",
          (Param("delta", "rad", 5 * DEG, 45 * DEG, display=1 / DEG, display_unit="deg"),), "soil"),
    Cause("rear_ratio", "rear/front sinkage ratio κ", (Param("kappa", "1", 0.02, 2.0),), "soil"),
    Cause("max_stress_angle", "max-stress angle coefficients a0, a1",
          (Param("a0", "1", 0.0, 1.0), Param("a1", "1", -0.6, 0.6)), "soil"),
    Cause("side_force_scale", "side-wall (bulldozing) force, as a factor",
          (Param("bulldozing_scale", "1", 0.0, 30.0),), "soil"),
    Cause("skid_bulldozing", "skid bulldozing: a braked or locked rim pushes a soil wedge ahead, the Rankine passive "
          "force of its front face (b × h) × the sliding share w, against the travel direction (empirical, CMU data)",
          (Param("front_wall_scale", "1", 0.0, 20.0),), "soil", ("one_wheel",)),
    Cause("grouser_effectiveness", "grouser forces, as a factor", (Param("grouser_scale", "1", 0.0, 5.0),), "soil"),
    Cause("speed_dependence", "lateral force rate sensitivity k_v: Fy × (1 + k_v ln(v / v_ref))",
          (Param("k_speed", "1", -0.6, 0.6),), "soil"),
    Cause("wheel_radius", "wheel radius different from the dataset's [wheel] radius_m (the grouser tips' radius "
          "given for the rim's, a tyre's diameter for its radius), as a factor; the kinematics (slip, speeds) stay as measured",
          (Param("radius_scale", "1", 0.25, 4.0, log=True),), "wheel", ("one_wheel",)),
    Cause("wheel_width", "wheel width different from the dataset's [wheel] width_m, as a factor (the width in contact "
          "with the sand: a rounded or tapered rim's, or the grousers' span for the rim's)",
          (Param("width_scale", "1", 0.25, 4.0, log=True),), "wheel", ("one_wheel",)),
    Cause("slip_radius", "slip radius: the radius r_s of the wheel's slip ratio (eq 10, ω r_s = v rolling without "
          "slip) × a factor on the rim's radius, or on the effective radius r_eff of eqs 37–41 with grousers (which "
          "sink and shear, so that the wheel rolls somewhere between its rim's and its tips' radius): the slip the "
          "grousers' passive force and the slip laws (slip, skid, slip-angle sinkage, side-wall relief) see; the "
          "rim's own motion (its spin against the travel, from the rows' rim speeds, or from their slip with the "
          "dataset's radius) stays as measured",
          (Param("slip_radius_scale", "1", 0.5, 2.0, log=True),), "wheel", ("one_wheel",)),
    Cause("sliding_sinkage", "sliding sinkage: exponent n + n_βs w sin|β|, w = 1 − rω/|v| the share of the travel "
          "the rim does not roll: a wheel whose rim turns slower than it travels (braked, locked, or rolling at a "
          "large slip angle) sinks deeper at a slip angle (empirical, CMU data)",
          (Param("n_beta_s", "1", -1.0, 3.0),), "soil"),
    Cause("skid_sinkage", "skid sinkage: exponent n + n_w w, w = 1 − rω/|v| the sliding share: a braked or locked "
          "wheel sinks deeper than a driven one at the same |slip| (a separate skid coefficient, as in Pavlov & "
          "Johnson's model; empirical, CMU data)", (Param("n_w", "1", -1.0, 3.0),), "soil"),
    Cause("side_wall_relief", "side-wall relief: a driven rim carries the soil beside it back, and the side wall's "
          "longitudinal part fades as exp(−k_r u), u = (rω − v_x)/|v| the rim's forward slip speed over the travel "
          "speed (empirical, CMU data)", (Param("side_wall_relief", "1", 0.0, 10.0),), "soil", ("one_wheel",)),
    Cause("side_face_shear", "side-face shear: the wheel's side face that pushes the side wall also carries the "
          "rim's interface strength c + p tanδ, against its sliding in its own plane (the travel plus the spin), as a "
          "factor: a driven rim's face is pushed forward, a freely rolling, braked or locked one's held back (CMU data)",
          (Param("side_face_shear", "1", 0.0, 5.0),), "soil", ("one_wheel",)),
    Cause("sideways_ploughing", "sideways ploughing: the normal stresses' fore–aft (compaction) resistance needs "
          "the wheel to advance into the soil ahead of it, 1 − exp(−3b|cot β|/(ε_p h)) of it with ε_p = "
          f"{PASSIVE_STRAIN_LOOSE_SAND:g} (passive earth pressure's mobilisation in a loose sand), so a wheel sliding "
          "along its axle has a fore–aft symmetric contact; it acts only within a few degrees of β = 90° (from "
          "about 85° at 40–75 mm of sinkage); no fitted parameter (CMU data)", (), "soil", ("one_wheel",),
          fixed=(("passive_mobilisation", PASSIVE_STRAIN_LOOSE_SAND),)),
    Cause("rig_load", "test-rig load: the load the soil carries is the rig's, W = W0 − k h, falling with the "
          "sinkage h (a counterweight, spring or cable taking up weight as the wheel sinks), not each row's "
          "measured load, which becomes data with its SD: a passively loaded wheel whose load reading "
          "scatters more than the soil feels (empirical, CMU data); for one-wheel data with the load's SD",
          (Param("rig_load_N", "N", 0.01, 1000.0, log=True, display_unit="N"),
           Param("rig_stiffness", "N/m", 0.0, 1.0e4, display=1e-3, display_unit="N/mm")), "setup", ("one_wheel",)),
    Cause("sinkage_offset", "sinkage gauge offset: the measured sinkage is the true one + z0, a zero error of the "
          "gauge (the start height above the sand the sinkage is reckoned from was not the assumed one, the CMU data's "
          "caveat 1); the rows' sinkage only, not that of static tests, which is reckoned from the first contact; "
          "for one-wheel data with measured sinkage",
          (Param("sinkage_offset", "m", -0.02, 0.02, display=1e3, display_unit="mm"),), "setup", ("one_wheel",)),
    Cause("skid_side_wall", "skid side wall: a braked or locked rim pushes its side wall across at the projected "
          "force F_s|sin β| (Pavlov & Johnson's skid side wall) rather than the rolling wheel's F_s sin²β (Ishigami), "
          "k_w × the sliding share w = 1 − rω/|v| of the way; zero straight ahead, sliding along the axle and once the "
          "rim turns at the travel speed (empirical, CMU data)",
          (Param("skid_side_wall", "1", 0.0, 5.0),), "soil", ("one_wheel",)),
    Cause("rover_weight", "rover mass (all masses and inertias), as a factor",
          (Param("mass_scale", "1", 0.5, 1.6),), "rover", ("traverse",)),
    Cause("slope_offset", "slope different from the recorded one",
          (Param("slope_offset", "rad", -6 * DEG, 6 * DEG, display=1 / DEG, display_unit="deg"),), "setup",
          ("traverse",)),
    Cause("heading_offset", "initial heading different from the recorded one",
          (Param("heading_offset", "rad", -12 * DEG, 12 * DEG, display=1 / DEG, display_unit="deg"),), "setup",
          ("traverse",)),
    Cause("wheel_speed_bias", "wheel rates different from the commanded ones, as a factor",
          (Param("wheel_rate_scale", "1", 0.6, 1.4),), "setup", ("traverse",)),
)}


# the causes that belong to a wheel and its test rather than to the soil: what a diagnosis from a
# soil already fitted on another wheel's data fits first (:func:`moonraker_mj.diagnose.search.stages_for`)
GEOMETRY_CAUSES = ("wheel_radius", "wheel_width")  # a wheel's measured geometry: not a cause for a literature wheel
WHEEL_AND_TEST_CAUSES = ("grouser_effectiveness", "slip_radius", "wheel_radius", "wheel_width", "rig_load",
                         "sinkage_offset")

# every cause's parameters by name (display factor and unit: what files and the JSON show)
PARAMS = {p.name: p for c in CATALOGUE.values() for p in c.params}


def base_value(pname, soil: ParameterSet, run_defaults=None):
    """The 'no change' value of a cause parameter for this soil (and run): ``run_defaults``
    gives those that scale with the data (the rig's load at zero sinkage: the median load, as
    :attr:`OneWheelProblem.start_values` has it)."""
    if run_defaults and pname in run_defaults:
        return float(run_defaults[pname])
    v = soil.values
    direct = {"c": v.c, "phi": v.phi, "n": v.n, "n1": v.n1, "n_beta": v.n_beta, "n_beta_s": v.n_beta_s, "n_w": v.n_w,
              "delta": v.rim_friction_angle, "kappa": v.kappa, "a0": v.a0, "a1": v.a1,
              "bulldozing_scale": v.bulldozing_scale, "front_wall_scale": v.front_wall_scale,
              "side_wall_relief": v.side_wall_relief, "side_face_shear": v.side_face_shear,
              "skid_side_wall": v.skid_side_wall,
              "shear_residual_ratio": v.shear_residual_ratio, "shear_softening_length": v.shear_softening_length,
              "grouser_scale": v.grouser_scale, "k_speed": v.k_speed}
    if pname in direct:
        return float(direct[pname])
    return {"slope_offset": 0.0, "heading_offset": 0.0, "rig_stiffness": 0.0, "sinkage_offset": 0.0}.get(pname, 1.0)


def apply_causes(soil: ParameterSet, causes, values: dict) -> tuple[ParameterSet, dict]:
    """A soil set and run overrides with the cause parameters ``values`` (SI) applied, and the
    ``fixed`` soil values of a cause without parameters (soil changes through
    :func:`moonraker_mj.variants.soil_variant`)."""
    changes, run = {}, {}
    for cause in causes:
        changes.update(dict(cause.fixed))
        for p in cause.params:
            (changes if cause.target == "soil" else run)[p.name] = float(values[p.name])
    return soil_variant(soil, changes), run


def sinkage_offset_of(run) -> float:
    """The sinkage gauge's zero error z0 [m] in the run overrides (cause ``sinkage_offset``): a
    row's measured sinkage is its true sinkage + z0. 0 without the cause."""
    return float((run or {}).get("sinkage_offset", 0.0))


def rig_of(run):
    """(W0 [N], k [N/m]) of the rig's load law (:func:`terramechanics.loading.rig_load_law`) in
    the run overrides, or None without the cause ``rig_load``."""
    if not run or "rig_load_N" not in run:
        return None
    return float(run["rig_load_N"]), float(run.get("rig_stiffness", 0.0))


# the wheel causes' factors and the wheel field each multiplies
WHEEL_SCALES = {"radius_scale": "r", "width_scale": "b", "slip_radius_scale": "slip_radius"}


def slip_radius_of(wheel: ParameterSet) -> float:
    """The wheel's slip radius [m]: its own ``slip_radius`` where the set gives one, else the rim's
    radius, or with grousers the effective radius of eqs 37–41."""
    v = wheel.values
    if v.slip_radius is not None:
        return float(v.slip_radius)
    return float(grouser_effective_radius(v.r, v.grouser_height, v.grouser_count)) if v.grouser_count > 0 else v.r


def wheel_of(wheel: ParameterSet, run) -> ParameterSet:
    """The wheel with the wheel causes' factors in the run overrides ``run`` applied (radius,
    width, slip radius; the slip radius scales the one the wheel rolls at after its radius is
    scaled); the wheel itself without any."""
    run = run or {}
    k = {name: float(run.get(name, 1.0)) for name in WHEEL_SCALES}
    if all(v == 1.0 for v in k.values()):
        return wheel
    w = wheel_variant(wheel, r=wheel.values.r * k["radius_scale"], b=wheel.values.b * k["width_scale"])
    if k["slip_radius_scale"] != 1.0:
        w = wheel_variant(w, slip_radius=slip_radius_of(w) * k["slip_radius_scale"])
    return w


RIG_LOAD_RANGE = (0.1, 10.0)  # the rig's W0 over the median load; its k up to the upper one × load / radius


def param_range(p: Param, soil: ParameterSet, wheel: ParameterSet | None = None,
                load: float | None = None) -> tuple[float, float]:
    """The cause parameter's bounds narrowed to what ``soil`` (and ``wheel``) allow: a scale
    (k_scale, kshear_scale) must keep every field it multiplies inside that field's valid range
    (toyoura's kx1 = −0.0403 m/rad may grow only 24.8×, not the scale's 50×, within [−1, 1]); a
    radius scale the wheel radius inside its own; the rim's friction angle δ at most φ (above it
    the rim acts as the soil, :attr:`SoilParameters.rim_friction_angle`, and the fit would be flat).
    The rig's load law scales with the data's median ``load`` [N] where it is given: W0 within
    :data:`RIG_LOAD_RANGE` × load, k from 0 to 10 loads per wheel radius."""
    lo, hi = p.lo, p.hi
    if p.name == "rig_load_N" and load:
        return RIG_LOAD_RANGE[0] * load, RIG_LOAD_RANGE[1] * load
    if p.name == "rig_stiffness" and load and wheel is not None:
        return 0.0, RIG_LOAD_RANGE[1] * load / wheel.values.r
    if p.name == "delta":
        return lo, min(hi, soil.values.phi)
    if p.name in WHEEL_SCALES and wheel is not None:  # the scaled field must stay in its own range
        field_name = WHEEL_SCALES[p.name]
        spec = field_specs(WheelParameters)[field_name]
        x = slip_radius_of(wheel) if field_name == "slip_radius" else getattr(wheel.values, field_name)
        return max(lo, spec.lo / x * (1 + 1e-9)), min(hi, spec.hi / x * (1 - 1e-9))
    if p.name in SCALES:
        sv = soil.values
        for f in SCALES[p.name][1]:
            v = getattr(sv, f)
            if not v:
                continue
            a, b = sorted(x / v for x in bounds(f)[:2])
            # a hair inside, so that an open field bound is not reached either
            lo, hi = max(lo, a * (1 + 1e-9) if a > 0 else a), min(hi, b * (1 - 1e-9) if b > 0 else b)
    return lo, hi


def has_range(cause: Cause, soil: ParameterSet, wheel: ParameterSet | None = None) -> bool:
    """Whether every parameter of ``cause`` has room to move for this soil (and wheel): the rim's
    friction angle has none on a soil with φ at or below its 5° floor."""
    return all(a < b for a, b in (param_range(p, soil, wheel) for p in cause.params))

