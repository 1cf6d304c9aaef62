"""The wheel–soil model: parameter sets + options → forces and moments, vectorised.

>>> from moonraker_mj.terramechanics import WheelSoilModel
>>> m = WheelSoilModel("toyoura", "pfm2-smooth", "b0")
>>> r = m.at_load(s=0.2, beta=0.0, W=16.985)          # quasi-static: solve Fz(h) = W
>>> round(float(r.sinkage_m) * 1e3, 3)                 # spec §3.4 row s = 0.2: 14.657 mm
14.657

Inputs broadcast against each other (NumPy rules); a table build evaluates ~10⁴ points in
one call, threaded over points, with no Python loop per point.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, fields

import numpy as np

from ..errors import MoonrakerError, SoilCannotCarry
from ..parameters import ParameterSet, load_soil, load_wheel
from . import kernel as K
from .bulldozing import hegedus_bulldozing_coefficients
from .grousers import grouser_effective_radius, passive_earth_pressure_coefficient
from .kinematics import V_EPS
from .loading import rig_load_law
from .options import options_made_for
from .pressure_sinkage import bekker_pressure_modulus, pressure_sinkage, reece_pressure_modulus

STANDARD_GRAVITY = 9.80665  # [m/s²] the soil parameters were measured on Earth
# Bumped whenever the physics changes the numbers (it is part of every force-table id).
MODEL_REVISION = "2026-12-15.2"
JFR07_SMOOTHING = math.radians(2.0)  # β0 of the smoothed JFR 2007 bulldozing form


@dataclass(frozen=True)
class WheelSoilResult:
    """Outputs of the wheel–soil model (arrays of the broadcast input shape).

    Forces [N] and moments [N·m] of the soil on the wheel, wheel frame (x forward,
    y left, z up), moments about the wheel centre.
    """

    sinkage_m: np.ndarray   # rim sinkage h [m]
    theta_f: np.ndarray     # entry angle [rad]
    theta_r: np.ndarray     # exit angle [rad] (≤ 0)
    theta_m: np.ndarray     # max-stress angle [rad]
    Fx: np.ndarray          # drawbar pull (incl. grousers, bulldozing) [N]
    Fy: np.ndarray          # side force (shear + bulldozing) [N]
    Fz: np.ndarray          # vertical force (incl. grousers) [N]
    Mx: np.ndarray          # roll moment [N·m]
    My: np.ndarray          # axle moment [N·m] (−Ty: the motor supplies +Ty in steady state)
    Mz: np.ndarray          # yaw moment [N·m]
    Fu: np.ndarray          # lateral shear force r b ∫τy dθ [N]
    Fs: np.ndarray          # bulldozing magnitude ∫Rb (r − h cosθ) dθ [N] (before the β combination)
    Fx_sigma: np.ndarray    # normal-stress part of Fx, −r b ∫σ sinθ dθ [N]
    Fxg: np.ndarray         # grouser drawbar pull [N]
    Fzg: np.ndarray         # grouser vertical force [N]
    Myg: np.ndarray         # grouser axle moment [N·m]
    status: np.ndarray      # 0 ok, 1 no contact, 2 bogged (cannot carry the load)

    @property
    def Ty(self):
        """Resistance torque magnitude, thesis eq 28 (Ty = −My)."""
        return -self.My

    def to_dict(self, degrees: bool = True) -> dict:
        """Scalar results as a JSON-able dict with unit-suffixed keys (CLI ``--json``)."""
        d = {
            "sinkage_m": self.sinkage_m, "Fx_N": self.Fx, "Fy_N": self.Fy, "Fz_N": self.Fz,
            "Mx_Nm": self.Mx, "My_Nm": self.My, "Mz_Nm": self.Mz,
            "Fu_N": self.Fu, "Fs_N": self.Fs, "Fx_sigma_N": self.Fx_sigma,
            "Fxg_N": self.Fxg, "Fzg_N": self.Fzg, "Myg_Nm": self.Myg,
        }
        for k in ("theta_f", "theta_r", "theta_m"):
            v = getattr(self, k)
            d[f"{k}_deg" if degrees else f"{k}_rad"] = np.degrees(v) if degrees else v
        d = {k: _py(v) for k, v in d.items()}
        d["status"] = STATUS_NAMES.get(int(np.max(self.status)), "?") if np.ndim(self.status) == 0 else [
            STATUS_NAMES[int(x)] for x in np.ravel(self.status)]
        return d


STATUS_NAMES = {K.OK: "ok", K.NO_CONTACT: "no_contact", K.BOGGED: "bogged"}


def _py(v):
    a = np.asarray(v)
    return float(a) if a.ndim == 0 else a.tolist()


def _as_set(kind, s):
    if isinstance(s, ParameterSet):
        return s
    return load_soil(s) if kind == "soil" else load_wheel(s)


class WheelSoilModel:
    """A wheel on a soil with a complete choice of model options.

    Parameters
    ----------
    soil, wheel : parameter-set names, paths or :class:`ParameterSet`
    options : preset name (``"b0"``, used as it is), options to change (``"nodes=40"``, a dict) on
        top of what the soil set was made for (its ``[made_for]``, over the default preset), or None
        for just that
    gravity : local gravity [m/s²] for the weight density γ = ρg (default: standard, 9.80665)
    """

    def __init__(self, soil="toyoura", wheel="pfm2", options=None, *, gravity=STANDARD_GRAVITY):
        self.soil = _as_set("soil", soil)
        self.wheel = _as_set("wheel", wheel)
        # the options the soil set was made for (the default preset where it says nothing), with
        # ``options`` on top (a named preset starts from that preset instead)
        self.options = options_made_for(self.soil.meta.made_for, options)
        if not (math.isfinite(gravity) and 0.1 <= gravity <= 30.0):
            raise MoonrakerError(f"gravity = {gravity!r} m/s² is outside the valid range [0.1, 30]")
        self.gravity = float(gravity)
        self.params = self._pack()

    # --- set-up -----------------------------------------------------------------------
    def _pack(self) -> K.KernelParams:
        s, w, o = self.soil.values, self.wheel.values, self.options
        gamma = s.rho * self.gravity
        if o["pressure"] == "reece":
            if s.k_phi_prime is None:
                raise MoonrakerError(
                    f"soil {self.soil.name!r} has no Reece moduli (k_c_prime, k_phi_prime); "
                    "use the model option pressure=bekker")
            k = reece_pressure_modulus(s.c, s.k_c_prime, s.k_phi_prime, gamma, w.b, s.n)
            k_num = float(k * w.b ** s.n)
        else:
            if s.k_phi is None:
                raise MoonrakerError(
                    f"soil {self.soil.name!r} has no Bekker moduli (k_c, k_phi); use the model option pressure=reece")
            k = bekker_pressure_modulus(s.k_c, s.k_phi, w.b)
            k_num = 0.0
        if not k > 0:
            raise MoonrakerError(f"soil {self.soil.name!r}: pressure modulus k = {k:g} Pa/m^n must be positive for b = {w.b} m")
        if o["shear"] == "anisotropic" and s.k_x0 is None:
            raise MoonrakerError(f"soil {self.soil.name!r} has no anisotropic moduli (k_x0, k_y0); use shear=isotropic")
        if o["shear"] == "isotropic" and s.k_iso is None:
            raise MoonrakerError(f"soil {self.soil.name!r} has no isotropic modulus k_iso; use shear=anisotropic")
        if o["rear_ratio"] == "slip_dependent" and s.kappa_poly is None:
            raise MoonrakerError(f"soil {self.soil.name!r} has no kappa_poly; use rear_ratio=constant")
        D1, D2 = hegedus_bulldozing_coefficients(s.phi, s.X_c)
        N = w.grouser_count
        r_e = w.slip_radius if w.slip_radius is not None else \
            float(grouser_effective_radius(w.r, w.grouser_height, N)) if N > 0 else w.r
        x, wt = (a.copy() for a in _gauss_legendre(int(o["nodes"])))  # copies: the cached pair is shared
        kp = s.kappa_poly or (s.kappa, 0.0, 0.0)
        aniso = s.k_x0 is not None
        return K.KernelParams(
            r=w.r, b=w.b, r_e=r_e, n_g=float(N), h_g=w.grouser_height,
            c=s.c, phi=s.phi, delta=s.rim_friction_angle, n=s.n, k=float(k), k_num=k_num,
            n1=s.n1, n_beta=s.n_beta, n_beta_s=s.n_beta_s, n_w=s.n_w,
            fs_scale=s.bulldozing_scale, fw_scale=s.front_wall_scale,
            k_relief=s.side_wall_relief, face_shear=s.side_face_shear,
            k_skid_wall=s.skid_side_wall, eps_p=s.passive_mobilisation,
            k_res=s.shear_residual_ratio, j_soft=s.shear_softening_length,
            g_scale=s.grouser_scale, k_speed=s.k_speed, v_ref=s.v_ref, gamma=gamma, a0=s.a0, a1=s.a1, kappa=s.kappa,
            kp0=kp[0], kp1=kp[1], kp2=kp[2],
            kx0=s.k_x0 if aniso else 0.0, kx1=s.k_x1, kx2=s.k_x2,
            ky0=s.k_y0 if aniso else 0.0, ky1=s.k_y1, ky2=s.k_y2,
            beta_clip=s.beta_clip, k_iso=s.k_iso if s.k_iso is not None else 0.0,
            D1=float(D1), D2=float(D2), N_phi=float(passive_earth_pressure_coefficient(s.phi)),
            beta0=JFR07_SMOOTHING,
            shear=K.CODES["shear"][o["shear"]], rear=K.CODES["rear_ratio"][o["rear_ratio"]],
            bulldozing=K.CODES["bulldozing"][o["bulldozing"]], yaw=K.CODES["yaw_moment"][o["yaw_moment"]],
            side_wall=K.CODES["side_wall"][o["side_wall"]],
            grousers=K.CODES["grousers"][o["grousers"]], lever=K.CODES["grouser_lever"][o["grouser_lever"]],
            buried=K.CODES["sinkage_limit"][o["sinkage_limit"]],
            sas=K.CODES["slip_angle_sinkage"][o["slip_angle_sinkage"]],
            sas_p=float(o["slip_angle_power"]), h_max=self.h_max_fraction * w.r, k_load=0.0,
            gl_x=np.ascontiguousarray(x), gl_w=np.ascontiguousarray(wt),
        )

    @property
    def h_max_fraction(self) -> float:
        """Largest sinkage the model solves for, as a fraction of r (option sinkage_limit)."""
        return K.H_MAX_FRACTION if self.options["sinkage_limit"] == "rim" else K.H_MAX_FRACTION_BURIED

    @property
    def h_bound(self) -> float:
        """Largest sinkage accepted as input [m]: r (rim; the geometry clips there), or 1.5 r (buried)."""
        return self.wheel.values.r if self.options["sinkage_limit"] == "rim" else self.params.h_max

    @property
    def slip_radius(self) -> float:
        """Radius in the slip ratio: r, or the grouser effective radius r_eff (eqs 37–41)."""
        return self.params.r_e

    def provenance(self) -> dict:
        return {
            "soil": self.soil.provenance(),
            "wheel": self.wheel.provenance(),
            "options": dict(self.options),
            "gravity_m_s2": self.gravity,
        }

    # --- evaluation -------------------------------------------------------------------
    def at_load(self, s, beta, W, *, h_guess=None, on_bogged="flag", load_stiffness=0.0) -> WheelSoilResult:
        """Quasi-static evaluation: the sinkage is solved from Fz(h) + Fzg(h) = W.

        s slip ratio [-] in [−1, 1]; beta slip angle [rad] in [−π/2, π/2]; W load [N] ≥ 0.
        ``on_bogged="raise"`` raises when the soil cannot carry W (h would exceed 0.999 r, or 1.5 r
        with the option sinkage_limit = buried). With ``load_stiffness`` k > 0 [N/m] the load
        falls with the sinkage, W − k h (a test rig's, :func:`loading.rig_load_law`; W is then
        the load at zero sinkage), solved together with it: the load carried is ``Fz``.
        """
        s, beta, W = _check_inputs(s=s, beta=beta, W=W)
        P = self._params_with(load_stiffness)
        shape = np.broadcast_shapes(s.shape, beta.shape, W.shape)
        sf, bf, Wf = (_vector(a, shape) for a in (s, beta, W))
        hg = np.zeros_like(sf) if h_guess is None else _vector(h_guess, shape)
        out = np.empty((sf.size, K.NOUT))
        K.many_at_load(P, sf, bf, Wf, hg, out)
        res = self._result(out, shape)
        if on_bogged == "raise" and np.any(res.status == K.BOGGED):
            Wmax = float(self.max_load(float(np.ravel(sf)[0]), float(np.ravel(bf)[0])))
            load = f"load W = {float(np.max(Wf)):g} N" if P.k_load == 0.0 else (
                f"rig load W − k h = {float(rig_load_law(P.h_max, np.max(Wf), P.k_load)):g} N at the deepest sinkage")
            raise SoilCannotCarry(
                f"{load} is beyond what soil {self.soil.name!r} can carry under wheel "
                f"{self.wheel.name!r} (sinkage would exceed {self.h_max_fraction:g} r; maximum ≈ {Wmax:.4g} N)")
        return res

    def at_sinkage(self, s, beta, h) -> WheelSoilResult:
        """Forces at a given rim sinkage h [m] (geometric sinkage; no load balance)."""
        s, beta, h = _check_inputs(s=s, beta=beta, h=(h, self.h_bound))
        shape = np.broadcast_shapes(s.shape, beta.shape, h.shape)
        sf, bf, hf = (_vector(a, shape) for a in (s, beta, h))
        out = np.empty((sf.size, K.NOUT))
        K.many_at_sinkage(self.params, sf, bf, hf, out)
        return self._result(out, shape)

    def at_velocity(self, vx, vy, omega, *, W=None, h=None, v_eps=V_EPS, h_guess=None, load_stiffness=0.0):
        """Velocity form, as the direct simulation uses it (spec §4 steps 0–9).

        vx, vy: wheel-centre velocity in the wheel frame [m/s]; omega: spin about +y [rad/s]
        (relative to the ground). Give the load W [N] (sinkage solved) or the sinkage h [m].
        ``h_guess`` [m] (with W): where the sinkage solve starts, per row (a nearby solution
        saves steps; values outside (0, h_max) start from the default). ``load_stiffness`` (with
        W): as in :meth:`at_load`. Returns (result, s, β): the regularised slip ratio and slip
        angle [rad] used.
        """
        if (W is None) == (h is None):
            raise MoonrakerError("give exactly one of W (load) or h (sinkage)")
        P = self._params_with(load_stiffness)
        if h is not None and P.k_load != 0.0:
            raise MoonrakerError("load_stiffness needs the load W (at zero sinkage), not a given sinkage h")
        vx, vy, omega = _check_inputs(vx=vx, vy=vy, omega=omega)
        load = _check_inputs(W=W)[0] if W is not None else None
        sink = _check_inputs(h=(h, self.h_bound))[0] if h is not None else None
        other = load if load is not None else sink
        shape = np.broadcast_shapes(vx.shape, vy.shape, omega.shape, other.shape)
        flat = [_vector(a, shape) for a in (vx, vy, omega, other)]
        Wf = flat[3] if load is not None else np.full(flat[0].size, -1.0)
        if load is None:
            hf = flat[3]
        elif h_guess is None:
            hf = np.zeros_like(Wf)
        else:
            hf = _vector(h_guess, shape)
        out = np.empty((flat[0].size, K.NOUT))
        slip = np.empty((flat[0].size, 2))
        K.many_velocity(P, flat[0], flat[1], flat[2], Wf, hf, float(v_eps), out, slip)
        return self._result(out, shape), slip[:, 0].reshape(shape), slip[:, 1].reshape(shape)

    def _params_with(self, load_stiffness) -> K.KernelParams:
        """The kernel's parameters with a load falling with the sinkage at ``load_stiffness`` [N/m]."""
        k = float(load_stiffness)
        if not (math.isfinite(k) and k >= 0.0):
            raise MoonrakerError(f"load_stiffness = {k:g} N/m is outside the valid range [0, inf) (finite)")
        return self.params if k == 0.0 else self.params._replace(k_load=k)

    def max_load(self, s=0.0, beta=0.0) -> float:
        """Largest load the soil carries at (s, β) before the sinkage reaches 0.999 r (or 1.5 r,
        option sinkage_limit) [N]."""
        h = self.params.h_max
        return float(self.at_sinkage(s, beta, h).Fz)

    def _result(self, out, shape) -> WheelSoilResult:
        cols = {name: out[:, i].reshape(shape) for i, name in enumerate(K.OUTPUTS)}
        cols["status"] = cols["status"].astype(np.int8)
        return WheelSoilResult(**{f.name: cols[f.name] for f in fields(WheelSoilResult)})

    # --- static sinkage (thesis eqs 4–7) ----------------------------------------------
    def static_sinkage(self, W, nodes=400):
        """Static sinkage of thesis eqs 4–7: symmetric contact (θr = −θs), pressure only.

        Solves W = ∫_{−θs}^{θs} p(r(cosθ − cosθs)) b r cosθ dθ for θs (to 1e-12 rad).
        Returns (h_s [m], θs [rad]); a load outside what the soil carries under the rim is an error.
        """
        W = float(W)
        h, ts = self.static_sinkages(np.array([W]), nodes)
        if not np.isfinite(h[0]):
            top = self._static_load(np.array([self._static_top]), nodes)[0]
            raise MoonrakerError(f"static load W = {W:g} N outside (0, {top:.4g}] N for this soil and wheel")
        return float(h[0]), float(ts[0])

    _static_top = math.acos(1.0 - K.H_MAX_FRACTION)  # θs of the deepest static sinkage, 0.999 r

    def _static_load(self, ts, nodes=400):
        """The load carried at half-angles ``ts`` (1-D) by the symmetric pressure-only contact."""
        r, b = self.wheel.values.r, self.wheel.values.b
        k, n = self.params.k, self.params.n
        x, w = _gauss_legendre(nodes)
        th = ts[:, None] * x[None, :]
        p = pressure_sinkage(r * (np.cos(th) - np.cos(ts)[:, None]), k, n)
        return ts * np.sum(w * p * b * r * np.cos(th), axis=1)

    def static_sinkages(self, W, nodes=400):
        """:meth:`static_sinkage` at every load of the 1-D array ``W`` at once (bisection on θs,
        monotone in it, to 1e-13 rad); NaN where the load is not in (0, what the soil carries at
        0.999 r]. Returns (h_s [m], θs [rad]) arrays."""
        W = np.asarray(W, dtype=float)
        top = self._static_load(np.array([self._static_top]), nodes)[0]
        ok = np.isfinite(W) & (W > 0.0) & (W <= top)
        lo, hi = np.full(W.shape, 1e-9), np.full(W.shape, self._static_top)
        Wc = np.where(ok, W, 0.5 * top)
        for _ in range(45):  # 1.6 rad / 2^45 < 1e-13 rad
            mid = 0.5 * (lo + hi)
            below = self._static_load(mid, nodes) < Wc
            lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
        ts = np.where(ok, 0.5 * (lo + hi), np.nan)
        return self.wheel.values.r * (1.0 - np.cos(ts)), ts


@functools.lru_cache(maxsize=8)
def _gauss_legendre(nodes):
    """Gauss–Legendre nodes and weights on [−1, 1], computed once per node count: an eigenvalue
    problem of that size (1 ms at 20 nodes, 60 ms at 400, 0.1–0.9 s at 800, more with the BLAS's
    threads busy), paid by every model otherwise."""
    return np.polynomial.legendre.leggauss(nodes)


def _vector(a, shape) -> np.ndarray:
    """``a`` broadcast to ``shape`` as the kernel takes it: a new writable C-contiguous float64
    vector. A broadcast view is read-only, and numba compiles a kernel once more for each mix of
    read-only and writable arguments (2.4 s each in a process with a cold cache: the test suite
    had made six of many_at_load)."""
    return np.array(np.broadcast_to(np.asarray(a, dtype=float), shape), dtype=float, order="C").reshape(-1)


def _check_inputs(**kw):
    """Validate s ∈ [−1, 1], β ∈ [−π/2, π/2], W ≥ 0, 0 ≤ h ≤ bound (r, or 1.5 r buried), all finite."""
    out = []
    for name, v in kw.items():
        bound = None
        if isinstance(v, tuple):
            v, bound = v
        a = np.asarray(v, dtype=float)
        if not np.all(np.isfinite(a)):
            bad = a[~np.isfinite(a)].ravel()[0]
            raise MoonrakerError(f"{_LABEL[name]} = {bad} is not finite")
        lo, hi = _RANGES[name] if bound is None else (0.0, bound)
        if a.size and (a.min() < lo or a.max() > hi):
            bad = a[(a < lo) | (a > hi)].ravel()[0]
            raise MoonrakerError(f"{_LABEL[name]} = {bad:g} is outside the valid range [{lo:g}, {hi:g}]")
        out.append(a)
    return out


_LABEL = {"s": "slip ratio s", "beta": "slip angle beta [rad]", "W": "load W [N]", "h": "sinkage h [m]",
          "vx": "velocity vx [m/s]", "vy": "velocity vy [m/s]", "omega": "spin omega [rad/s]"}
_RANGES = {"s": (-1.0, 1.0), "beta": (-math.pi / 2, math.pi / 2), "W": (0.0, math.inf),
           "vx": (-math.inf, math.inf), "vy": (-math.inf, math.inf), "omega": (-math.inf, math.inf)}
