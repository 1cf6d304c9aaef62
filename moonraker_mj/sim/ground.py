"""The ground a rover drives on: the tilted plane, or an elevation grid (MuJoCo ``hfield``).

``--terrain`` takes ``plane`` (the default: the scene's plane z = 0 under gravity tilted by the
slope), the analytic grids ``ramp:DEG``, ``bump:HEIGHT_M,WIDTH_M`` and ``crater:DEPTH_M,RADIUS_M``,
or a file: ``FILE.npy`` (elevations in metres) or a 16-bit ``FILE.png`` (grey 0 … 65535 → 0 … Z m),
with ``--terrain-size X_M,Y_M`` (``X_M,Y_M,Z_M`` for a PNG). A grid is under vertical gravity (so
``ramp:20`` at ``--slope 0`` is the heightfield twin of ``--slope 20``), centred on the start (the
world origin), with its features placed as :func:`analytic_elevation` says.

Arrays: ``elevation[iy, ix]`` [m] at x = −X/2 + ix·dx, y = −Y/2 + iy·dy (row 0 at −y, as MuJoCo
stores an hfield). Files are read the way an image or a map is looked at: their row 0 is the
+y edge (north), column 0 the −x edge (west).

The horizon frame over a grid is that of its reference plane z = a x + b y + c (the base surface
of an analytic grid, the least-squares plane of a file): z_h its upward normal, x_h the world x
axis projected into it (heading 0 drives along x_h), y_h = z_h × x_h (up-slope on a ramp). The
summary's side slip, drift angle and distance are measured in it (docs/cosim.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np

from ..errors import MoonrakerError, check_range

ANALYTIC = {"ramp": ("DEG",), "bump": ("HEIGHT_M", "WIDTH_M"), "crater": ("DEPTH_M", "RADIUS_M")}
DEFAULT_SIZE = (12.0, 8.0)   # [m] extent x, y of an analytic grid (the rover starts at its centre)
# node spacing of an analytic grid [m]: a ramp is a plane at any spacing (and a coarse grid collides
# faster: MuJoCo tests every prism under a wheel); a bump or crater gets 10-15 nodes across
SPACING = {"ramp": lambda v: 0.25, "bump": lambda v: min(max(v[1] / 10, 0.01), 0.05),
           "crater": lambda v: min(max(v[1] / 15, 0.01), 0.05)}
FEATURE_X = 1.0              # [m] a bump's crest and a crater's near rim lie this far ahead of the start
HFIELD_BASE = 0.1            # [m] depth of MuJoCo's hfield box below its lowest point
MAX_NODES = 4_000_000        # a grid beyond this many nodes is refused (memory; MuJoCo stores float32)
STEEP_DEG = 60.0             # a grid steeper than this somewhere gets a warning (elevation units?)
USAGE = ("--terrain plane|ramp:DEG|bump:HEIGHT_M,WIDTH_M|crater:DEPTH_M,RADIUS_M|FILE.npy|FILE.png "
         "(files with --terrain-size X_M,Y_M, a PNG with X_M,Y_M,Z_M)")


@dataclass(frozen=True)
class Ground:
    """A plane (``elevation`` None) or an elevation grid with its reference plane."""

    text: str = "plane"                     # the --terrain value it was made from
    elevation: np.ndarray | None = None     # (ny, nx) [m], row 0 at −y
    size: tuple = (0.0, 0.0)                # full extent (X, Y) [m]
    gradient: tuple = (0.0, 0.0)            # reference plane z = a x + b y + c: (a, b)
    offset: float = 0.0                     # its c [m]
    warnings: tuple = field(default=())     # suspicious input, said with the run's warnings

    @property
    def is_plane(self) -> bool:
        return self.elevation is None

    @property
    def shape(self) -> tuple:
        return (0, 0) if self.elevation is None else self.elevation.shape

    def axes(self):
        """(x nodes, y nodes) [m] of the grid."""
        ny, nx = self.shape
        return (np.linspace(-self.size[0] / 2, self.size[0] / 2, nx), np.linspace(-self.size[1] / 2, self.size[1] / 2, ny))

    def horizon(self) -> np.ndarray:
        """Rows x_h, y_h, z_h (world coordinates) of the horizon frame; the identity on the plane."""
        a, b = self.gradient
        if a == 0.0 and b == 0.0:
            return np.eye(3)
        x = np.array([1.0, 0.0, a]) / math.hypot(1.0, a)
        z = np.array([-a, -b, 1.0]) / math.sqrt(1.0 + a * a + b * b)
        return np.vstack([x, np.cross(z, x), z])

    def height_at(self, x, y):
        """Elevation [m] at (x, y), bilinear between nodes, clamped at the edges (0 on the plane)."""
        if self.elevation is None:
            return np.zeros_like(np.asarray(x, float))
        gx, gy = self.axes()
        fx = np.clip((np.asarray(x, float) - gx[0]) / (gx[1] - gx[0]), 0, len(gx) - 1)
        fy = np.clip((np.asarray(y, float) - gy[0]) / (gy[1] - gy[0]), 0, len(gy) - 1)
        ix, iy = np.minimum(fx.astype(int), len(gx) - 2), np.minimum(fy.astype(int), len(gy) - 2)
        tx, ty = fx - ix, fy - iy
        e = self.elevation
        return ((e[iy, ix] * (1 - tx) + e[iy, ix + 1] * tx) * (1 - ty)
                + (e[iy + 1, ix] * (1 - tx) + e[iy + 1, ix + 1] * tx) * ty)

    def bounds(self) -> tuple:
        """(x_lo, x_hi, y_lo, y_hi) [m] of the grid; infinite for the plane."""
        if self.elevation is None:
            return (-math.inf, math.inf, -math.inf, math.inf)
        return (-self.size[0] / 2, self.size[0] / 2, -self.size[1] / 2, self.size[1] / 2)

    def describe(self) -> dict:
        """What the run's JSON and sidecar say of the ground."""
        if self.elevation is None:
            return {"terrain": self.text}
        ny, nx = self.shape
        return {"terrain": self.text, "size_m": list(self.size), "nodes": [nx, ny],
                "spacing_m": [self.size[0] / (nx - 1), self.size[1] / (ny - 1)],
                "elevation_range_m": [float(self.elevation.min()), float(self.elevation.max())],
                "reference_gradient": list(self.gradient), "horizon_frame": self.horizon().tolist()}


def parse_ground(text: str = "plane", size=None) -> Ground:
    """The ground of ``--terrain TEXT`` (and ``--terrain-size``: a sequence or ``"X,Y[,Z]"``)."""
    text = str(text).strip()
    sz = parse_size(size)
    if text == "plane":
        if sz is not None:
            raise MoonrakerError("--terrain-size applies to a heightfield terrain, not to --terrain plane")
        return Ground()
    name, _, args = text.partition(":")
    if name in ANALYTIC:
        return analytic_ground(text, name, args, sz)
    if text.lower().endswith((".npy", ".png")):
        return file_ground(text, sz)
    raise MoonrakerError(f"--terrain {text!r} is not a terrain; use {USAGE}")


def parse_size(size):
    """``--terrain-size`` as a tuple of 2 or 3 positive lengths [m], or None."""
    if size is None:
        return None
    if isinstance(size, str):
        try:
            size = [float(v) for v in size.split(",")]
        except ValueError:
            raise MoonrakerError(f"--terrain-size {size!r}: give X_M,Y_M (and Z_M for a PNG), e.g. 10,8") from None
    size = tuple(size)
    if len(size) not in (2, 3):
        raise MoonrakerError(f"--terrain-size {','.join(map(str, size))}: give 2 lengths X_M,Y_M (3 for a PNG: X_M,Y_M,Z_M)")
    for label, v in zip(("X", "Y", "Z"), size):
        check_range(f"--terrain-size {label}", v, 0.0, 1e4, unit="m", lo_open=True)
    return tuple(float(v) for v in size)


def analytic_ground(text, name, args, size) -> Ground:
    """A ramp, bump or crater grid (:func:`analytic_elevation`) on ``size`` (default 12 × 8 m)."""
    labels = ANALYTIC[name]
    try:
        vals = [float(v) for v in args.split(",")] if args else []
    except ValueError:
        vals = None
    if vals is None or len(vals) != len(labels):
        raise MoonrakerError(f"--terrain {text!r}: {name} takes {','.join(labels)}, e.g. {name}:"
                             f"{ {'ramp': '20', 'bump': '0.1,0.5', 'crater': '0.3,1.5'}[name] }")
    if size is not None and len(size) != 2:
        raise MoonrakerError(f"--terrain-size: an analytic terrain takes X_M,Y_M, not {len(size)} lengths")
    if name == "ramp":
        check_range(f"--terrain {name} DEG", vals[0], -60.0, 60.0, unit="deg")
    else:
        check_range(f"--terrain {name} {labels[0]}", vals[0], 0.0, 10.0, unit="m", lo_open=True)
        check_range(f"--terrain {name} {labels[1]}", vals[1], 0.0, 100.0, unit="m", lo_open=True)
    X, Y = size or DEFAULT_SIZE
    spacing = SPACING[name](vals)
    nx, ny = max(2, int(round(X / spacing)) + 1), max(2, int(round(Y / spacing)) + 1)
    check_nodes(text, nx, ny)
    gx, gy = np.linspace(-X / 2, X / 2, nx), np.linspace(-Y / 2, Y / 2, ny)
    elev = analytic_elevation(name, vals, *np.meshgrid(gx, gy))
    b = math.tan(math.radians(vals[0])) if name == "ramp" else 0.0
    return Ground(text, elev, (X, Y), (0.0, b), 0.0, steepness_warnings(text, elev, X, Y))


def analytic_elevation(name, vals, x, y) -> np.ndarray:
    """Elevation [m] at (x, y) of the analytic terrains, the rover starting at the origin facing +x:

    * ``ramp`` α: z = y tan α, rising toward +y (up-slope to the rover's left at heading 0);
    * ``bump`` h, w: a ridge across the path, z = h cos²(π (x − 1 m)/w) for |x − 1 m| < w/2;
    * ``crater`` d, R: a bowl z = −d cos²(π ρ/(2R)), ρ the distance from (1 m + R, 0), for ρ < R.
    """
    if name == "ramp":
        return y * math.tan(math.radians(vals[0]))
    if name == "bump":
        h, w = vals
        u = (x - FEATURE_X) / w
        return np.where(np.abs(u) < 0.5, h * np.cos(math.pi * u) ** 2, 0.0)
    d, R = vals
    rho = np.hypot(x - (FEATURE_X + R), y)
    return np.where(rho < R, -d * np.cos(0.5 * math.pi * rho / R) ** 2, 0.0)


def file_ground(text, size) -> Ground:
    """An elevation grid from ``.npy`` (metres) or a 16-bit ``.png`` (grey → 0 … Z m), row 0 the +y edge."""
    path = Path(text).expanduser()
    png = path.suffix.lower() == ".png"
    need = "X_M,Y_M,Z_M" if png else "X_M,Y_M"
    if size is None or len(size) != (3 if png else 2):
        raise MoonrakerError(f"--terrain {text}: give its size with --terrain-size {need}"
                             + (" (Z_M: the elevation of white, grey 65535)" if png else ""))
    if not path.is_file():
        raise MoonrakerError(f"--terrain {text}: no such file")
    raw = read_png(path) * (size[2] / 65535.0) if png else read_npy(path)
    if raw.ndim != 2 or min(raw.shape) < 2:
        raise MoonrakerError(f"{path}: elevation must be a 2-D array of at least 2 x 2 (rows along y, columns "
                             f"along x), got shape {raw.shape}")
    bad = np.argwhere(~np.isfinite(raw))
    if len(bad):
        r, c = bad[0]
        raise MoonrakerError(f"{path}: elevation is {raw[r, c]} at row {r}, column {c} (row 0 the +y edge) and "
                             f"{len(bad)} node(s) in all; fill them (e.g. by interpolation)")
    check_nodes(text, raw.shape[1], raw.shape[0])
    elev = np.ascontiguousarray(raw[::-1], dtype=float)  # row 0 at −y, as MuJoCo stores it
    X, Y = size[:2]
    gx, gy = np.linspace(-X / 2, X / 2, elev.shape[1]), np.linspace(-Y / 2, Y / 2, elev.shape[0])
    A = np.column_stack([np.repeat(gx[None, :], len(gy), 0).ravel(), np.repeat(gy[:, None], len(gx), 1).ravel(),
                         np.ones(elev.size)])
    (a, b, c), *_ = np.linalg.lstsq(A, elev.ravel(), rcond=None)
    return Ground(text, elev, (X, Y), (float(a), float(b)), float(c), steepness_warnings(text, elev, X, Y))


def read_npy(path) -> np.ndarray:
    try:
        a = np.load(path, allow_pickle=False)
    except (OSError, ValueError, EOFError) as e:
        raise MoonrakerError(f"{path}: not a readable .npy array ({e})") from None
    if not np.issubdtype(a.dtype, np.number) or np.issubdtype(a.dtype, np.complexfloating):
        raise MoonrakerError(f"{path}: elevations must be real numbers, got dtype {a.dtype}")
    return a.astype(float)


def read_png(path) -> np.ndarray:
    """A 16-bit grey PNG as an array of grey levels 0 … 65535 (8-bit images are refused)."""
    from PIL import Image  # heavy, and only for a PNG terrain (Pillow comes with matplotlib)

    try:
        with Image.open(path) as im:
            mode = im.mode
            a = np.asarray(im)
    except OSError as e:
        raise MoonrakerError(f"{path}: not a readable PNG ({e})") from None
    if mode not in ("I;16", "I;16B", "I;16L", "I"):
        raise MoonrakerError(f"{path}: a PNG terrain must be 16-bit greyscale (mode I;16), got mode {mode!r}; "
                             "8 bits give steps of 1/255 of the range")
    return a.astype(float)


def check_nodes(text, nx, ny) -> None:
    if nx * ny > MAX_NODES:
        raise MoonrakerError(f"--terrain {text}: {nx} x {ny} nodes is more than {MAX_NODES}; use a coarser grid "
                             "or a smaller --terrain-size")


def steepness_warnings(text, elev, X, Y) -> tuple:
    """A warning where the grid is steeper than :data:`STEEP_DEG` between neighbouring nodes: a rover
    cannot drive there, and elevations in the wrong unit (mm for m) look like this."""
    ny, nx = elev.shape
    gy, gx = np.gradient(elev, Y / (ny - 1), X / (nx - 1))
    steepest = math.degrees(math.atan(float(np.max(np.hypot(gx, gy)))))
    if steepest <= STEEP_DEG:
        return ()
    return (f"--terrain {text}: the ground is {steepest:.0f} deg steep in places (over {STEEP_DEG:g} deg); "
            f"are the elevations in metres and the size right?",)


def add_to_spec(ground: Ground, spec: "mujoco.MjSpec") -> None:
    """Put ``ground`` into a scene: a grid replaces the world's plane geoms (keeping their contact
    settings and material), as an ``hfield`` geom named ``terrain``. The plane leaves the scene as it is."""
    if ground.is_plane:
        return
    planes = [g for g in spec.worldbody.geoms if int(g.type) == int(mujoco.mjtGeom.mjGEOM_PLANE)]
    like = planes[0] if planes else None
    attrs = {k: (getattr(like, k).copy() if hasattr(getattr(like, k), "copy") else getattr(like, k))
             for k in ("condim", "friction", "contype", "conaffinity", "solref", "solimp", "material", "rgba")} \
        if like is not None else {"condim": 1, "friction": [0.0, 0.0, 0.0], "contype": 1, "conaffinity": 1}
    for g in planes:
        spec.delete(g)
    e = ground.elevation
    lo, hi = float(e.min()), float(e.max())
    top = max(hi - lo, 1e-6)
    hf = spec.add_hfield(name="terrain", nrow=e.shape[0], ncol=e.shape[1],
                         size=[ground.size[0] / 2, ground.size[1] / 2, top, HFIELD_BASE])
    hf.userdata = ((e - lo) / top).astype(np.float32).ravel().tolist()
    geom = spec.worldbody.add_geom(name="terrain", type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="terrain",
                                   pos=[0.0, 0.0, lo])
    for k, v in attrs.items():
        setattr(geom, k, v)
