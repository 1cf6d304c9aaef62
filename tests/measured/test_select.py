"""Rows chosen by their conditions (`moonraker diagnose --select`): the rows kept and counted, and
a clear refusal naming the condition for anything else."""

import json

import pytest

from moonraker_mj.cli import main
from moonraker_mj.errors import MoonrakerError
from moonraker_mj.measured import load_dataset, select_rows
from moonraker_mj.synth import synth_one_wheel, synth_traverse


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    return load_dataset(synth_one_wheel(tmp_path_factory.mktemp("sel") / "d", effect="none", seed=1))


def test_the_rows_meeting_every_condition_are_kept_and_counted(data):
    """96 rows (8 slips × 0, 8, 16, 30° × 3 loads): up to 16° keeps 72, with a load and a slip
    condition fewer; `and` and `,` join alike; the slip angle is its magnitude."""
    kept, rec = select_rows(data, "slip_angle_deg <= 16")
    assert len(kept) == 72 and rec == {"expression": "slip_angle_deg <= 16", "rows_kept": 72, "rows_left_out": 24}
    both, rec2 = select_rows(data, "slip_angle_deg <= 16 and slip_ratio >= 0")
    same, _ = select_rows(data, "slip_angle_deg<=16, slip_ratio>=0")
    assert len(both) == len(same) == 72 * 6 // 8 and rec2["rows_left_out"] == 96 - len(both)


@pytest.mark.parametrize("text, message", [
    ("slip_angle_deg ~ 16", "is not NAME OP NUMBER"),
    ("Fx_N > 0", "'Fx_N' is not a condition of these rows"),   # an output: choosing by it would bias the fit
    ("slip_angle_deg > 90", "no row of"),
    (" , ", "no condition"),
])
def test_a_bad_selection_is_refused_naming_it(data, text, message):
    with pytest.raises(MoonrakerError, match=message):
        select_rows(data, text)


def test_diagnose_select_reports_the_rows_and_traverses_are_refused(tmp_path, capsys):
    """The CLI: the result's `selection` and the summary's rows line (and its held-out errors per
    output); on a traverse a clear error."""
    path = synth_one_wheel(tmp_path / "d", effect="none", seed=1)
    assert main(["diagnose", str(path), "--select", "slip_angle_deg <= 16", "--quick", "--no-write", "--json",
                 "--quiet"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["rows"] == 72 and res["selection"]["rows_left_out"] == 24
    assert main(["diagnose", str(path), "--select", "slip_angle_deg <= 16", "--quick", "--no-write", "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "rows: 72 of 96 (slip_angle_deg <= 16)" in out
    assert f"(Fx/W {res['gain']['held_out_details_after']['Fx_rmse_over_load']:.4f}, Fy/W " in out  # held out per output
    trav = synth_traverse(tmp_path / "t", effect="none", seed=1, runs=((10.0, 0.0, 0.03),), duration=2.0)
    assert main(["diagnose", str(trav), "--select", "load_N > 1", "--no-write", "--quiet"]) == 2
    assert "for one-wheel data, not traverses" in capsys.readouterr().err
