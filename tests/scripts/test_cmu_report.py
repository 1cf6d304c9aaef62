"""scripts/cmu_report.py: a user's mistake is refused before any pass starts (the report takes
about half an hour), with the option, the value and the valid range."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "cmu_report.py"


@pytest.fixture(scope="module")
def report():
    spec = importlib.util.spec_from_file_location("cmu_report", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("argv, message", [
    (["--jobs", "3"], "--jobs = 3 is outside the valid range [1, 2]"),
    (["--jobs", "0"], "--jobs = 0 is outside the valid range [1, 2]"),
    # the most causes: any number the catalogue has (the evidence decides by default)
    (["--max-causes", str(len(CATALOGUE) + 1)], f"--max-causes = {len(CATALOGUE) + 1} is outside the valid range "
                                                f"[1, {len(CATALOGUE)}]"),
    (["--beam", "0"], "--beam = 0 is outside the valid range"),
    (["--exclude", "no_such_cause"], "--exclude: 'no_such_cause' is not a cause of the catalogue"),
])
def test_bad_options_are_refused_before_anything_runs(report, tmp_path, capsys, argv, message):
    out = tmp_path / "out"
    assert report.main([*argv, "--data", str(tmp_path / "no-data"), "--out", str(out)]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_missing_data_is_named(report, tmp_path, capsys):
    assert report.main(["--data", str(tmp_path / "no-data"), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "no-data" in err and "not found" in err
    assert not (tmp_path / "out").exists()


def test_the_le_75_subset_is_the_rows_up_to_75_degrees(report):
    class Rows:
        name = "d"
        beta = np.radians([0.0, 45.0, 75.0, 75.4, 90.0])

        def subset(self, keep, name):
            return keep, name

    keep, name = report._subset(Rows(), None)
    assert keep.tolist() == [True, True, True, True, False] and name == "d_beta_le_75"
