"""Soil maps: which soil set lies where, so that each wheel takes the soil under its contact.

A soil map is a TOML file (``--soil-map FILE``) of regions over the ground, in world x, y [m]
(the rover starts at the origin facing +x):

    default = "toyoura"                 # outside every region (optional; default: --soil)
    resolution = 0.02                   # [m] cell of the raster the polygons are drawn on (optional)

    [[region]]                          # later regions lie over earlier ones
    soil = "cmu-lab-sand"
    polygon = [[1.0, -4.0], [6.0, -4.0], [6.0, 4.0], [1.0, 4.0]]

or a raster of soil names, ``[raster] file = "soils.csv"`` (a CSV of names, row 0 the +y edge,
column 0 the −x edge, as a map is looked at), ``size = [X_M, Y_M]`` and optionally
``centre = [X_M, Y_M]`` (default the origin). Internally both are one raster of soil codes
(:attr:`SoilMap.codes`, row 0 at −y) with the soils it names (:attr:`SoilMap.soils`).
"""

from __future__ import annotations

import csv
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import MoonrakerError, check_range
from ..parameters import load_soil

KEYS = ("default", "resolution", "region", "raster")
MAX_CELLS = 4_000_000


@dataclass(frozen=True)
class SoilMap:
    """Soil codes on a raster: ``codes[iy, ix]`` for x0 + ix·dx ≤ x < …, y0 + iy·dy ≤ y < …;
    ``default`` outside it; code i is the soil ``soils[i]`` (a set's name or path, or the set)."""

    soils: tuple
    codes: np.ndarray
    origin: tuple = (0.0, 0.0)
    cell: tuple = (math.inf, math.inf)
    default: int = 0
    source: str = ""

    @property
    def is_uniform(self) -> bool:
        return len(self.soils) == 1

    def geometry(self) -> np.ndarray:
        """(x0, y0, dx, dy, default) as the compiled lookup takes it."""
        return np.array([*self.origin, *self.cell, float(self.default)])

    def soil_at(self, x, y) -> np.ndarray:
        """Soil codes at points (x, y) [m] (arrays)."""
        x, y = np.asarray(x, float), np.asarray(y, float)
        fx, fy = (x - self.origin[0]) / self.cell[0], (y - self.origin[1]) / self.cell[1]
        inside = (fx >= 0) & (fy >= 0) & (fx < self.codes.shape[1]) & (fy < self.codes.shape[0])
        out = np.full(np.broadcast(x, y).shape, self.default, dtype=np.int64)
        out[inside] = self.codes[fy[inside].astype(int), fx[inside].astype(int)]
        return out

    def names(self) -> list:
        """The soils' names (a set given as an object by its name)."""
        return [getattr(s, "name", str(s)) for s in self.soils]

    def describe(self) -> dict:
        return {"soil_map": self.source or None, "soils": self.names(), "default_soil": self.names()[self.default]}


def uniform_soil(soil) -> SoilMap:
    """One soil everywhere (a set's name, path or the set itself)."""
    return SoilMap((soil,), np.zeros((1, 1), dtype=np.int64))


def load_soil_map(path, default_soil) -> SoilMap:
    """The soil map of a TOML file (module docstring), every soil it names checked to be a soil set."""
    p = Path(path).expanduser()
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise MoonrakerError(f"--soil-map {path}: no such file") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as e:
        raise MoonrakerError(f"--soil-map {p}: not a readable TOML file ({e})") from None
    for k in doc:
        if k not in KEYS:
            raise MoonrakerError(f"{p}: unknown key {k!r}; known: {', '.join(KEYS)}")
    if ("region" in doc) == ("raster" in doc):
        raise MoonrakerError(f"{p}: give either [[region]] tables (polygons) or a [raster], one of the two")
    soils = [check_soil(p, "default", doc["default"]) if "default" in doc else default_soil]
    if "raster" in doc:
        codes, origin, cell = raster_codes(p, doc["raster"], soils)
    else:
        res = check_range("resolution", doc.get("resolution", 0.02), 1e-3, 10.0, unit="m", where=str(p))
        codes, origin, cell = polygon_codes(p, doc["region"], res, soils)
    return SoilMap(tuple(soils), codes, origin, cell, 0, str(p))


def check_soil(path, item, name) -> str:
    """``name`` if it is a soil set (by name or path), else a one-line error naming the file and item."""
    if not isinstance(name, str) or not name:
        raise MoonrakerError(f"{path}: {item} = {name!r} must be the name of a soil set")
    try:
        load_soil(name)
    except MoonrakerError as e:
        raise MoonrakerError(f"{path}: {item}: {e}") from None
    return name


def code_of(soils: list, name: str) -> int:
    if name not in soils:
        soils.append(name)
    return soils.index(name)


def polygon_codes(path, regions, res, soils) -> tuple:
    """The regions' polygons drawn on a raster of cell ``res`` over their bounding box (even–odd rule)."""
    if not isinstance(regions, list) or not regions or not all(isinstance(r, dict) for r in regions):
        raise MoonrakerError(f"{path}: region must be [[region]] tables, at least one")
    polys = []
    for i, r in enumerate(regions, start=1):
        unknown = [k for k in r if k not in ("soil", "polygon")]
        if unknown:
            raise MoonrakerError(f"{path}: region {i}: unknown key {unknown[0]!r}; known: soil, polygon")
        code = code_of(soils, check_soil(path, f"region {i} soil", r.get("soil")))
        pts = r.get("polygon")
        ok = isinstance(pts, list) and len(pts) >= 3 and all(
            isinstance(q, list) and len(q) == 2 and all(isinstance(v, (int, float)) and not isinstance(v, bool)
                                                       and math.isfinite(v) for v in q) for q in pts)
        if not ok:
            raise MoonrakerError(f"{path}: region {i} polygon must be a list of at least 3 [x, y] points in metres")
        polys.append((code, np.asarray(pts, float)))
    allp = np.vstack([q for _, q in polys])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    nx, ny = max(1, int(math.ceil((hi[0] - lo[0]) / res))), max(1, int(math.ceil((hi[1] - lo[1]) / res)))
    if nx * ny > MAX_CELLS:
        raise MoonrakerError(f"{path}: the regions span {nx} x {ny} cells of {res:g} m; give a coarser resolution")
    xc, yc = lo[0] + (np.arange(nx) + 0.5) * res, lo[1] + (np.arange(ny) + 0.5) * res
    X, Y = np.meshgrid(xc, yc)
    codes = np.zeros((ny, nx), dtype=np.int64)
    for code, q in polys:
        codes[inside_polygon(q, X, Y)] = code
    return codes, (float(lo[0]), float(lo[1])), (res, res)


def inside_polygon(poly, X, Y) -> np.ndarray:
    """Whether points (X, Y) lie inside the polygon (vertices (n, 2)), by the even–odd rule."""
    inside = np.zeros(X.shape, dtype=bool)
    x0, y0 = poly[:, 0], poly[:, 1]
    x1, y1 = np.roll(x0, -1), np.roll(y0, -1)
    for a, b, c, d in zip(x0, y0, x1, y1):
        crosses = (b > Y) != (d > Y)
        with np.errstate(divide="ignore", invalid="ignore"):
            xs = a + (Y - b) * (c - a) / (d - b)
        inside ^= crosses & (X < xs)
    return inside


def raster_codes(path, raster, soils) -> tuple:
    """A CSV of soil names (row 0 the +y edge) of ``size`` [m] centred at ``centre``."""
    if not isinstance(raster, dict):
        raise MoonrakerError(f"{path}: raster must be a table with file and size")
    unknown = [k for k in raster if k not in ("file", "size", "centre")]
    if unknown:
        raise MoonrakerError(f"{path}: raster: unknown key {unknown[0]!r}; known: file, size, centre")
    size, centre = raster.get("size"), raster.get("centre", [0.0, 0.0])
    for key, v in (("size", size), ("centre", centre)):
        if not (isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                                            for x in v)):
            raise MoonrakerError(f"{path}: raster.{key} must be [X_M, Y_M], two numbers")
    for label, v in zip("XY", size):
        check_range(f"raster.size {label}", v, 0.0, 1e4, unit="m", where=str(path), lo_open=True)
    f = Path(str(raster.get("file", "")))
    f = f if f.is_absolute() else path.parent / f
    try:
        rows = [[c.strip() for c in row] for row in csv.reader(f.read_text(encoding="utf-8").splitlines()) if row]
    except (OSError, UnicodeDecodeError) as e:
        raise MoonrakerError(f"{path}: raster.file {f}: not readable ({e})") from None
    if not rows or any(len(r) != len(rows[0]) for r in rows):
        raise MoonrakerError(f"{f}: a soil raster needs rows of equal length (a CSV of soil names)")
    if len(rows) * len(rows[0]) > MAX_CELLS:
        raise MoonrakerError(f"{f}: {len(rows)} x {len(rows[0])} cells is more than {MAX_CELLS}")
    names = {n for r in rows for n in r}
    lookup = {n: code_of(soils, check_soil(f, f"cell soil {n!r}", n)) for n in sorted(names)}
    codes = np.array([[lookup[n] for n in r] for r in rows[::-1]], dtype=np.int64)
    ny, nx = codes.shape
    dx, dy = size[0] / nx, size[1] / ny
    return codes, (centre[0] - size[0] / 2, centre[1] - size[1] / 2), (dx, dy)
