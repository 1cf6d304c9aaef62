"""The summary-data reader (moonraker_mj.measured.summary): a table of runs as papers publish it,
read with the same checks as the other formats; refusals name the file, row, column and value."""

import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.measured import SummaryDataset, load_dataset, load_summary

MANIFEST = '[rover]\nset = "moonraker"\n\n[soil]\nset = "toyoura"\n\n[summary]\nfile = "runs.csv"\n'
HEADER = "run,slope_deg,heading_deg,speed_m_s,duration_s,side_slip_pct,side_slip_pct_sd\n"


def _write(tmp_path, rows, manifest=MANIFEST, header=HEADER):
    d = tmp_path / "t"
    d.mkdir(exist_ok=True)
    (d / "manifest.toml").write_text(manifest)
    (d / "runs.csv").write_text(header + "".join(r + "\n" for r in rows))
    return d


def test_a_table_of_runs_reads_in_si_and_is_picked_by_load_dataset(tmp_path):
    """Side slip in % becomes a share of the distance, its SD likewise; the label is the run's
    number; load_dataset tells it from a traverse folder by its [summary] table."""
    d = _write(tmp_path, ["1,10,7,0.03,60,9.09,0.5", "2,20,15,0.03,60,1.07,0.5"])
    ds = load_dataset(d)
    assert isinstance(ds, SummaryDataset) and ds.rover == "moonraker" and ds.soil == "toyoura"
    a, b = ds.runs
    assert (a.label, a.slope_deg, a.heading_deg, a.speed, a.duration) == ("run 1", 10.0, 7.0, 0.03, 60.0)
    assert a.side_slip == pytest.approx(0.0909) and a.side_slip_sd == pytest.approx(0.005) and a.drift_angle_deg is None
    assert ds.assumed_sd == () and ds.warnings == ()
    assert load_summary(d / "manifest.toml").runs[1].side_slip == pytest.approx(0.0107)
    # a drift angle alone, without its SD: read, and the SD said to be assumed
    d = _write(tmp_path, ["10,0,0.03,60,4.5"], header="slope_deg,heading_deg,speed_m_s,duration_s,drift_angle_deg\n")
    ds = load_summary(d)
    assert ds.runs[0].drift_angle_deg == 4.5 and ds.runs[0].label == "row 2" and ds.assumed_sd == ("drift_angle_deg",)


@pytest.mark.parametrize("rows, header, pattern", [
    (["1,10,7,3,60,9.09,0.5"], HEADER, r"row 2, column 'speed_m_s': value 3 is outside .* at most 1 m/s"),
    (["1,10,7,0.03,60,120,0.5"], HEADER, r"row 2, column 'side_slip_pct': value 120 .* cannot exceed the distance"),
    (["1,10,7,0.03,60,9,0"], HEADER, r"column 'side_slip_pct_sd': value 0 .* an SD above 0"),
    (["1,10,7,0.03,0.5,9,1"], HEADER, r"column 'duration_s': value 0.5"),
    (["1,0.17,0.1,0.03,60,9,1", "2,0.35,0.2,0.03,60,1,1"], HEADER, r"look like radians \(0.35 rad"),
    (["1,10,7,0.03,60"], "run,slope_deg,heading_deg,speed_m_s,duration_s\n", r"no measured outcome"),
    (["1,10,7,0.03,60,9,1"], HEADER.replace("side_slip_pct,", "sideslip_pct,"),
     r"unknown column 'sideslip_pct'; did you mean 'side_slip_pct'"),
    (["1,10,7,0.03,sixty,9,1"], HEADER, r"row 2, column 'duration_s': value 'sixty' is not a number"),
])
def test_bad_tables_are_refused_naming_row_and_column(tmp_path, rows, header, pattern):
    with pytest.raises(MoonrakerError, match=pattern):
        load_summary(_write(tmp_path, rows, header=header))


def test_suspicious_units_warn_and_repeated_runs_merge(tmp_path):
    """Side slips all within ±1 % look like shares of the distance (a warning the dataset carries);
    a row given twice is merged and said; an unknown manifest table is refused."""
    d = _write(tmp_path, ["1,10,7,0.03,60,0.09,0.01", "2,20,15,0.03,60,0.3,0.01", "3,20,15,0.03,60,0.3,0.01"])
    ds = load_summary(d)
    assert len(ds.runs) == 2 and ds.duplicates[0] == {"run": "run 3", "repeats": "run 2", "merged": True}
    assert any("a share of the distance" in w for w in ds.warnings) and any("merged" in w for w in ds.warnings)
    with pytest.raises(MoonrakerError, match=r"unknown table 'sumary'"):
        load_summary(_write(tmp_path, ["1,10,7,0.03,60,9,1"], manifest=MANIFEST + '[sumary]\nx = 1\n'))
    with pytest.raises(MoonrakerError, match=r"\[summary\] file = '../x.csv': a path inside"):
        load_summary(_write(tmp_path, ["1,10,7,0.03,60,9,1"], manifest=MANIFEST.replace('"runs.csv"', '"../x.csv"')))
