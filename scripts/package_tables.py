"""Regenerate the force tables the package ships (moonraker_mj/forcetable/data/).

    python scripts/package_tables.py

Builds the table of each run in ``moonraker_mj.sim.packaged.PACKAGED_RUNS`` (the default
``moonraker run``) with the current code, writes it compressed into the package's folder and
removes the tables no packaged run asks for. Run it after any change to the wheel–soil model's
sources, a shipped run's parameter sets or the table grid (``tests/sim/test_packaged.py``
fails until then). Prints one JSON object: the files written with their sizes.
"""

from __future__ import annotations

import json
import sys

from moonraker_mj.sim.packaged import packaged_problems, write_packaged_tables


def main() -> int:
    paths = write_packaged_tables()
    out = {"tables": [{"path": str(p), "npz_bytes": p.stat().st_size,
                       "json_bytes": p.with_suffix(".json").stat().st_size} for p in paths],
           "problems": packaged_problems()}
    print(json.dumps(out, indent=2))
    return 1 if out["problems"] else 0


if __name__ == "__main__":
    sys.exit(main())
