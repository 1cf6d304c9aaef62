"""What ``moonraker table`` reports of a force table: where it is, whether it was built, its
interpolation error, and which part of it lies beyond the data a fitted set was made from."""

from __future__ import annotations

import time

from .._io import check_output_dir
from ..parameters import ParameterSet, load_soil, load_wheel, outside_domain_of
from .build import get_table


def table_summary(soil="toyoura", wheel="pfm2", options=None, *, rover="moonraker", directory=None,
                  rebuild=False, progress=True, gravity=None) -> dict:
    """The force table of this model, from the cache or built (:func:`get_table`), summarised.

    ``directory`` (``--dir``) is checked to be a writable folder first, also when the table
    is cached. A table covers every slip state; of a fitted set, ``beyond_fitted_domain`` says
    which part its data does not.
    """
    if directory:
        check_output_dir(directory, "--dir", create=False)
    t0 = time.perf_counter()
    table, path, built = get_table(soil, wheel, options, rover=rover, directory=directory, rebuild=rebuild,
                                   progress=progress, gravity=gravity)
    err = table.meta.get("interpolation_error", {}).get("error", {})
    g = table.grid
    sets = [s if isinstance(s, ParameterSet) else load(s) for s, load in ((soil, load_soil), (wheel, load_wheel))]
    beyond = outside_domain_of(sets, slip_ratio=g.slip_ratio, slip_angle=g.slip_angle_rad, load=g.load_N[g.load_N > 0])
    return {"path": str(path), "table_id": table.table_id, "points": g.points,
            "build_s": table.meta["build_s"] if built else 0.0, "cached": not built,
            "wall_s": time.perf_counter() - t0, "shape": list(g.shape),
            "max_interpolation_error": {k: v["max"] for k, v in err.items()}, "beyond_fitted_domain": beyond}


def table_lines(summary: dict) -> list[str]:
    """:func:`table_summary` in words: the table, and its largest interpolation error where it
    was measured (the notes of ``beyond_fitted_domain`` are said apart)."""
    what = "cached" if summary["cached"] else "built"
    lines = [f"{what} table {summary['table_id']}: {summary['points']} points {summary['shape']} -> {summary['path']}"]
    err = summary["max_interpolation_error"]
    if err:
        worst = max(err, key=err.get)
        lines.append(f"  interpolation error on the traverse region: max {100 * err[worst]:.3f} % ({worst})")
    return lines
