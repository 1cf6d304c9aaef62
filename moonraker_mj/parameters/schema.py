"""Parameter-set schemas: every field with its symbol, SI unit, meaning and valid range.

A parameter set is a TOML file (see ``parameters/data/*/``).  Values are given either as
a bare number in the field's SI unit or as an inline table
``{ value = 38.0, unit = "deg", source = "..." }``; the loader converts to SI once, checks
the range and names file, key, value and range on any error.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import types
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

DEG = math.pi / 180.0

# Accepted units per canonical SI unit: factor to SI.
UNIT_FACTORS: dict[str, dict[str, float]] = {
    "Pa": {"Pa": 1.0, "kPa": 1e3},
    "rad": {"rad": 1.0, "deg": DEG},
    "m": {"m": 1.0, "cm": 1e-2, "mm": 1e-3},
    "m/rad": {"m/rad": 1.0},
    "m/rad^2": {"m/rad^2": 1.0},
    "1": {"1": 1.0, "-": 1.0},
    "kg/m^3": {"kg/m^3": 1.0, "g/cm^3": 1e3},
    "N/m^(n+1)": {"N/m^(n+1)": 1.0, "kN/m^(n+1)": 1e3},
    "N/m^(n+2)": {"N/m^(n+2)": 1.0, "kN/m^(n+2)": 1e3},
    "kg": {"kg": 1.0},
    "kg*m^2": {"kg*m^2": 1.0},
    "count": {"count": 1.0},
    "m/s": {"m/s": 1.0, "mm/s": 1e-3},
}


@dataclass(frozen=True)
class FieldSpec:
    """Metadata of one parameter: symbol, SI unit, meaning, valid range, source equation."""

    symbol: str
    unit: str
    description: str
    lo: float
    hi: float
    required: bool = True
    lo_open: bool = False
    hi_open: bool = False
    shape: tuple[int, ...] = ()  # () scalar, (3,) vector, (4, 3) matrix
    equation: str = ""
    # an angle given in deg below this looks like radians typed as degrees, and is refused
    # (a friction angle under 1.5° is not a granular soil; 1.5 rad is beyond the valid range)
    radians_below_deg: float = 0.0


def _f(symbol, unit, description, lo, hi, required=True, **kw) -> Any:
    return field(
        default=None if not required else dataclasses.MISSING,
        metadata={"spec": FieldSpec(symbol, unit, description, lo, hi, required, **kw)},
    )


@dataclass(frozen=True)
class SetMeta:
    """Provenance of a parameter set."""

    name: str
    kind: str  # literature | measured | fitted
    title: str = ""
    source: str = ""
    made_for: dict = field(default_factory=dict)  # model options the set was made for
    notes: str = ""
    path: str = ""  # file it was loaded from
    fitted_from: tuple = ()
    # a fitted set's record of its fit ([fit] table, :func:`moonraker_mj.parameters.parse_fit_record`):
    # the verdict on it and the range of the data it was fitted on (``domain``, SI)
    fit: dict = field(default_factory=dict)


KINDS = ("literature", "measured", "fitted")


@dataclass(frozen=True)
class SoilParameters:
    """Soil parameters (SI).  Pressure law: Reece (k'c, k'phi) and/or Bekker (kc, kphi)."""

    c: float = _f("c", "Pa", "cohesion", 0.0, 1e5, equation="eq 14")
    phi: float = _f("φ", "rad", "internal friction angle", 0.0, 60 * DEG, lo_open=True, equation="eq 14",
                    radians_below_deg=1.5)
    n: float = _f("n", "1", "pressure-sinkage exponent", 0.2, 3.0, equation="eq 2-3")
    rho: float = _f("ρ", "kg/m^3", "bulk (mass) density; weight density γ = ρ g", 100.0, 4000.0, equation="eq 3, 24")
    a0: float = _f("a0", "1", "max-stress angle coefficient", 0.0, 1.0, equation="eq 13")
    a1: float = _f("a1", "1", "max-stress angle slip coefficient", -1.0, 1.0, equation="eq 13")
    kappa: float = _f("κ", "1", "rear/front sinkage ratio (constant)", 0.0, 2.0, lo_open=True, equation="eq 9")
    k_x0: float = _f("kx0", "m", "longitudinal shear modulus at β = 0", 1e-4, 5.0, required=False, equation="eq 15")
    k_x1: float = _f("kx1", "m/rad", "kx(β) linear coefficient in |β|", -1.0, 1.0, required=False)
    k_x2: float = _f("kx2", "m/rad^2", "kx(β) quadratic coefficient", -1.0, 1.0, required=False)
    k_y0: float = _f("ky0", "m", "lateral shear modulus at β = 0", 1e-4, 5.0, required=False, equation="eq 18")
    k_y1: float = _f("ky1", "m/rad", "ky(β) linear coefficient in |β|", -1.0, 1.0, required=False)
    k_y2: float = _f("ky2", "m/rad^2", "ky(β) quadratic coefficient", -1.0, 1.0, required=False)
    beta_clip: float = _f("β_clip", "rad", "|β| at which kx(β), ky(β) stop changing", 0.0, 90 * DEG, required=False)
    k_iso: float = _f("K", "m", "isotropic shear modulus", 1e-4, 5.0, required=False, equation="eq 14")
    k_c_prime: float = _f("k'c", "1", "Reece cohesive modulus", 0.0, 1e6, required=False, equation="eq 3")
    k_phi_prime: float = _f("k'φ", "1", "Reece frictional modulus (used with γ = ρg)", 0.0, 1e6, required=False, equation="eq 3")
    k_c: float = _f("kc", "N/m^(n+1)", "Bekker cohesive modulus", -1e8, 1e9, required=False, equation="eq 2")
    k_phi: float = _f("kφ", "N/m^(n+2)", "Bekker frictional modulus", 0.0, 1e12, required=False, equation="eq 2")
    kappa_poly: tuple = _f(
        "κ(s)", "1", "slip-dependent rear ratio κ0 + κ1 s + κ2 s² (s ≥ 0)", -10.0, 10.0, required=False, shape=(3,)
    )
    delta: float = _f("δ", "rad", "rim–soil interface friction angle: the rim's shear strength c + σ tanδ "
                      "(absent: φ, the rim shears the soil itself; above φ it acts as φ)", 0.0, 60 * DEG,
                      lo_open=True, required=False, radians_below_deg=1.5)
    X_c: float = _f("Xc", "rad", "soil destructive angle (default 45° − φ/2)", 0.0, 90 * DEG, required=False, lo_open=True, equation="eq 25")
    # submodels that extend the thesis's model (defaults: off / as modelled)
    n1: float = _f("n1", "1", "slip-sinkage: exponent n + n1 s_t, s_t the total slip (Ding et al. 2011; default 0)", -3.0, 3.0, required=False)
    n_beta: float = _f("n_β", "1", "slip-angle sinkage: exponent + n_β (1 − cos β), or n_β (1 − w)(1 − cos β)² under "
                       "slip_angle_sinkage = rolling_sliding (empirical, CMU data; default 0)", -3.0, 3.0, required=False)
    n_beta_s: float = _f("n_βs", "1", "sliding sinkage: exponent + n_βs w sin|β|, w the sliding share 1 − rω/|v| "
                         "(empirical, CMU data; default 0)", -3.0, 3.0, required=False)
    n_w: float = _f("n_w", "1", "skid sinkage: exponent + n_w w, w the sliding share 1 − rω/|v|: a braked or locked "
                    "wheel sinks deeper than a driven one at the same |s| (empirical, CMU data; default 0)",
                    -3.0, 3.0, required=False)
    shear_residual_ratio: float = _f("K_r", "1", "strain softening: the residual share of the shear strength a dense "
                                     "sand keeps sheared far past its peak (Wong's hump; default 1: off)", 0.01, 1.0,
                                     required=False)
    shear_softening_length: float = _f("j_s", "m", "strain softening: the shear displacement over which the strength "
                                       "falls to its residual (default 0.05 m)", 1e-4, 10.0, required=False)
    bulldozing_scale: float = _f("", "1", "scale of the side-wall bulldozing force (default 1)", 0.0, 50.0, required=False)
    front_wall_scale: float = _f("", "1", "skid bulldozing: scale of the Rankine passive force of the rim's front "
                                 "face, mobilised by the sliding share (empirical, CMU data; default 0: off)",
                                 0.0, 20.0, required=False)
    side_wall_relief: float = _f("k_r", "1", "side-wall relief: the side wall's longitudinal part × exp(−k_r u), u = "
                                 "(rω − v_x)/|v| > 0 the rim's forward slip speed over the travel speed (empirical, "
                                 "CMU data; default 0: off)", 0.0, 50.0, required=False)
    side_face_shear: float = _f("", "1", "side-face shear: scale of the shear the leading side face carries, the rim's "
                                "interface strength c + p tanδ under the side wall's push p, against the face's sliding "
                                "in its plane (CMU data; default 0: off)", 0.0, 10.0, required=False)
    skid_side_wall: float = _f("k_w", "1", "skid side wall: a rim that does not roll with its travel pushes its side "
                               "wall across at F_s|sin β| (Pavlov & Johnson) rather than F_s sin²β (Ishigami), k_w × "
                               "its sliding share w of the way (bulldozing = ishigami_code only; empirical, CMU data; "
                               "default 0: off)", 0.0, 10.0, required=False)
    passive_mobilisation: float = _f("ε_p", "1", "sideways ploughing: the share of the sinkage the soil ahead must "
                                     "be pushed to mobilise the normal stresses' fore–aft resistance, which is "
                                     "1 − exp(−3b|cot β|/(ε_p h)) of it (passive earth pressure, Δ/H ≈ 0.04 for a "
                                     "loose sand; default 0: off, the whole resistance at every slip angle)",
                                     0.0, 1.0, required=False)
    grouser_scale: float = _f("", "1", "grouser effectiveness, scale of the grouser forces (default 1)", 0.0, 10.0, required=False)
    k_speed: float = _f("k_v", "1", "lateral rate sensitivity: Fy × (1 + k_v ln(v/v_ref)) (default 0)", -1.0, 1.0, required=False)
    v_ref: float = _f("v_ref", "m/s", "reference speed of k_v (default 0.03 m/s)", 1e-4, 10.0, required=False)

    @property
    def rim_friction_angle(self) -> float:
        """The rim's friction angle: δ, or φ where δ is absent, and never above φ (a rim rougher
        than the soil shears the soil itself)."""
        return self.phi if self.delta is None else min(self.delta, self.phi)

    def __post_init__(self):
        if self.k_x1 is None:
            object.__setattr__(self, "k_x1", 0.0)
        for k in ("k_x2", "k_y1", "k_y2"):
            if getattr(self, k) is None:
                object.__setattr__(self, k, 0.0)
        if self.beta_clip is None:
            object.__setattr__(self, "beta_clip", 90 * DEG)
        if self.X_c is None:
            object.__setattr__(self, "X_c", math.pi / 4 - self.phi / 2)
        for k, default in (("n1", 0.0), ("n_beta", 0.0), ("n_beta_s", 0.0), ("n_w", 0.0), ("bulldozing_scale", 1.0), ("front_wall_scale", 0.0),
                           ("side_wall_relief", 0.0), ("side_face_shear", 0.0), ("skid_side_wall", 0.0), ("passive_mobilisation", 0.0), ("grouser_scale", 1.0),
                           ("shear_residual_ratio", 1.0), ("shear_softening_length", 0.05),
                           ("k_speed", 0.0), ("v_ref", 0.03)):
            if getattr(self, k) is None:
                object.__setattr__(self, k, default)
        if self.k_c_prime is None and self.k_phi_prime is not None:
            object.__setattr__(self, "k_c_prime", 0.0)
        if self.k_c is None and self.k_phi is not None:
            object.__setattr__(self, "k_c", 0.0)


@dataclass(frozen=True)
class WheelParameters:
    """Rigid wheel geometry (SI)."""

    r: float = _f("r", "m", "rim radius", 0.01, 2.0)
    b: float = _f("b", "m", "wheel width", 0.005, 2.0)
    grouser_count: int = _f("N", "count", "number of grousers (0: smooth)", 0, 200)
    grouser_height: float = _f("h_g", "m", "grouser height", 0.0, 0.5)
    grouser_thickness: float = _f("t_g", "m", "grouser thickness (documentation only)", 0.0, 0.1, required=False)
    slip_radius: float = _f("r_s", "m", "slip radius: the radius the slip ratio and the rolling kinematics take, "
                            "ω r_s = v rolling without slip (default: r for a smooth rim, r_eff of eqs 37–41 with "
                            "grousers; a fitted wheel may give its own)", 0.005, 2.5, required=False, equation="eq 10, 37-41")


WHEEL_SIDES = ("left", "right")


@dataclass(frozen=True)
class RoverWheel:
    """One wheel of a rover's MJCF, as a rover set's ``[[wheels]]`` table names it (every key
    optional but one of ``body`` and ``joint``; empty means "found": see docs/bring-your-rover.md)."""

    body: str = ""       # the wheel body ("": the body of ``joint``)
    joint: str = ""      # its hinge joint ("": the body's one hinge)
    wheel_set: str = ""  # the wheel set ("": the rover set's ``wheel_set``)
    side: str = ""       # left | right, for skid steering ("": from the sign of y in the rover's frame)
    geom: str = ""       # its collision geom ("": the body's one sphere or cylinder that collides)
    driven: bool = True  # False: a free-rolling wheel without an actuator


WHEEL_KEYS = tuple(f.name for f in dataclasses.fields(RoverWheel))


@dataclass(frozen=True)
class RoverParameters:
    """A rover: its MJCF and wheels, and (optionally) masses and inertias that replace the MJCF's.

    Without ``mjcf`` the rover is Moonraker's MJCF (``models/moonraker/scene.xml``), as for the
    sets written before rovers had their own models (thesis Tables 2, 3). The masses, inertias
    and wheel positions are optional: given, they replace the MJCF's (the wheel positions must
    agree with it); absent, the MJCF's hold.
    """

    wheel_set: str = field(metadata={"spec": FieldSpec("", "", "name of the wheel set (of every wheel that names none)", 0, 0)})
    mjcf: str = field(default=None, metadata={"spec": FieldSpec(
        "", "", "the rover's MJCF scene: a path relative to the set's file or to the models/ folder "
        "(default: moonraker/scene.xml)", 0, 0, required=False)})
    body_mass: float = _f("m0", "kg", "main-body mass", 0.01, 1e4, required=False)
    body_inertia: tuple = _f("I0", "kg*m^2", "main-body principal inertias (x, y, z)", 1e-8, 1e4, shape=(3,),
                             lo_open=True, required=False)
    wheel_mass: float = _f("m_w", "kg", "mass of one wheel", 1e-3, 1e3, required=False)
    wheel_inertia: tuple = _f("I_w", "kg*m^2", "wheel principal inertias (x, y, z)", 1e-9, 1e3, shape=(3,),
                              lo_open=True, required=False)
    wheel_positions: tuple = _f(
        "x̃_i", "m", "wheel centres in the body frame: 1 FL, 2 RL, 3 RR, 4 FR", -5.0, 5.0, shape=(4, 3), required=False
    )
    body_size: tuple = _f("", "m", "main-body box full size (x, y, z), for drawing and the belly collider", 0.01, 5.0, shape=(3,), required=False)
    wheels: tuple = field(default=(), metadata={"spec": FieldSpec(
        "", "wheels", "the wheels: [[wheels]] tables (body or joint, wheel_set, side, geom, driven); "
        "none: found by the convention of docs/bring-your-rover.md", 0, 0, required=False)})

    @property
    def total_mass(self) -> float:
        """Main body and four wheels [kg] (a set of Moonraker's geometry, with its masses)."""
        return self.body_mass + 4 * self.wheel_mass

    @property
    def has_masses(self) -> bool:
        """Whether the set gives the main body's and the wheels' masses (else the MJCF's hold)."""
        return self.body_mass is not None and self.wheel_mass is not None


SCHEMAS = {"soil": SoilParameters, "wheel": WheelParameters, "rover": RoverParameters}


@functools.cache
def field_specs(cls) -> Mapping[str, FieldSpec]:
    """The specs of a schema's fields by name, in their order; read-only and made once per schema
    (a fit checks its trial values against them hundreds of thousands of times)."""
    return types.MappingProxyType({f.name: f.metadata["spec"] for f in dataclasses.fields(cls)})
