"""Bad and unusual inputs, one case a row: a small edit of a good file (or a command), and the
one-line refusal or the visible warning it must give. Nothing wrong gets through silently, and a
refused command leaves nothing on disk.

The one-wheel cases edit a synthetic dataset (a hidden cohesion on Toyoura, the PFM2 smooth
wheel), the traverse cases a hand-made two-run folder; each case runs the reader or the command
only up to its refusal, so the table runs in seconds.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.cli import main
from moonraker_mj.measured import load_dataset, load_one_wheel, load_traverse

from .test_data_formats import MANIFEST as ONE_RUN  # the one-run manifest of the formats' tests

G = 9.80665


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    """(CSV text, TOML text) of a good one-wheel dataset: 96 rows, forces, sinkage and their SDs."""
    from moonraker_mj.synth import synth_one_wheel

    p = synth_one_wheel(tmp_path_factory.mktemp("base") / "d", effect="cohesion", magnitude=800.0, seed=0)
    return p.read_text(), p.with_suffix(".toml").read_text()


def _table(csv):
    lines = csv.strip("\n").split("\n")
    return lines[0].split(","), [ln.split(",") for ln in lines[1:]]


def _text(head, rows, end="\n"):
    return "\n".join([",".join(head)] + [",".join(r) for r in rows]) + end


def scale(column, factor, rows=None):
    """An edit: ``column`` × ``factor`` (in ``rows``, row indices; default every row)."""
    def edit(csv, toml):
        head, body = _table(csv)
        j = head.index(column)
        for i, r in enumerate(body):
            if rows is None or i in rows:
                r[j] = f"{float(r[j]) * factor:.10g}"
        return _text(head, body), toml
    return edit


def add_column(name, of, factor):
    """An edit: a new column ``name`` = ``of`` × ``factor``."""
    def edit(csv, toml):
        head, body = _table(csv)
        j = head.index(of)
        return _text(head + [name], [r + [f"{float(r[j]) * factor:.10g}"] for r in body]), toml
    return edit


def text_edit(fn):
    """An edit of the CSV text alone."""
    return lambda csv, toml: (fn(csv), toml)


def toml_edit(old, new):
    return lambda csv, toml: (csv, toml.replace(old, new))


def twice(csv, toml):
    head, body = _table(csv)
    return _text(head, body + body), toml


def deep_rows(k):
    """An edit: ``k`` rows sink to 1.2 × the radius, beyond the r Toyoura's rim-limited model solves."""
    def edit(csv, toml):
        head, body = _table(csv)
        j = head.index("sinkage_m")
        for r in body[:k]:
            r[j] = f"{1.2 * 0.09:.6g}"
        return _text(head, body), toml
    return edit


def cut_inside_last_value(csv, toml):
    return csv.rstrip("\n")[:-3], toml  # "0.0005" -> "0.0": the file ends inside its last field


def cut_between_fields(csv, toml):
    text = csv.rstrip("\n")
    return text[:text.rfind(",")], toml  # the last line loses its last field


def latin1(csv, toml):
    head, body = _table(csv)
    body[4][0] = body[4][0] + "é"  # written below as Latin-1
    return _text(head, body), toml


ONE_WHEEL_REFUSED = [
    # (id, edit, the message fragment)
    ("loads in kg", scale("load_N", 1 / G), r"column 'load_N': the horizontal force is a median 3\.\d+ × the load .*"
                                            r"the loads in kg \(or kgf\)\?"),
    ("loads and Fz in kg, forces in N", lambda c, t: scale("load_N", 1 / G)(*add_column("Fz_N", "load_N", 1.0)(c, t)),
     r"loads in kg"),
    ("Fz in kg beside loads in N", add_column("Fz_N", "load_N", 1 / G), r"column 'Fz_N': .*Fz in kg"),
    ("forces in kN", lambda c, t: scale("Fx_N", 1e-3)(*scale("Fy_N", 1e-3)(c, t)), r"\(kN\?\)"),
    ("forces in mN", lambda c, t: scale("Fx_N", 1e3)(*scale("Fy_N", 1e3)(c, t)), r"force over 20 times the load"),
    ("loads in mN", scale("load_N", 1e3), r"mean pressure above 500 kPa.*\(mN\?\)"),
    ("radius 10 × too large", toml_edit("radius_m = 0.09", "radius_m = 0.9"),
     r"d\.toml: \[wheel\] radius_m = 0\.9 m: .* a radius typed 10 × too large"),
    ("radius in cm", toml_edit("radius_m = 0.09", "radius_m = 9"), r"radius_m = 9 m: larger than any rover wheel .*cm\?"),
    ("width in mm", toml_edit("width_m = 0.08", "width_m = 80"), r"width_m = 80 m: .*cm\? mm\? \(80 cm = 0\.8 m; 80 mm = 0\.08 m\)"),
    ("slip angles in radians", scale("slip_angle_deg", math.pi / 180), r"look like radians .*30 deg"),
    ("sinkage in mm", scale("sinkage_m", 1e3), r"column 'sinkage_m': sinkage exceeds 1\.5 × the wheel radius .*mm\?"),
    ("sinkage in cm", scale("sinkage_m", 1e2), r"column 'sinkage_m': sinkage exceeds .*cm\?"),
    ("speeds in cm/s", scale("travel_speed_m_s", 100),
     r"column 'travel_speed_m_s': travel speed 2 m/s, faster than the 1 m/s .*\(96 of 96 rows: cm/s\?"),
    ("speeds in mm/s", scale("travel_speed_m_s", 1000), r"travel speed over 10 m/s: units clearly off \(cm/s\? mm/s\?"),
    ("sinkage SDs in mm", scale("sinkage_m_sd", 1e3), r"column 'sinkage_m_sd': the SDs are typically 3\d\.\d × .*mm\? .*0\.5 mm = 0\.0005 m"),
    ("force SDs in mN", scale("Fx_N_sd", 1e3), r"column 'Fx_N_sd': the SDs are typically"),
    ("side force of the other sign", scale("Fy_N", -1.0), r"Fy has the sign of the slip angle .*flip the column's sign"),
    ("pull of the other sign", scale("Fx_N", -1.0), r"column 'Fx_N': Fx > 0 in \d+ of the \d+ braked rows .*flip"),
    ("loads of the other sign", scale("load_N", -1.0), r"load must be > 0 N \(every load is negative.*flip"),
    ("sinkage of the other sign", scale("sinkage_m", -0.5), r"the sinkage is negative in 96 of 96 rows.*flip the sign"),
    ("slip in percent", scale("slip_ratio", 100), r"slip ratio outside \[-1, 1\] \(the column looks like percent"),
    ("most rows beyond the model's sinkage", deep_rows(60), r"deeper than the 0\.999 r the model solves .*\(60 of 96 rows"),
    ("a file cut between fields", cut_between_fields, r"row 97: 9 values for 10 columns; the file ends inside this line"),
    ("a byte that is not UTF-8", latin1, r"d\.csv, row 6, column 'slip_ratio': byte 0xe9 is not UTF-8"),
]


@pytest.mark.parametrize("edit, pattern", [pytest.param(e, p, id=i) for i, e, p in ONE_WHEEL_REFUSED])
def test_bad_one_wheel_data_is_refused_with_its_unit(tmp_path, base, edit, pattern):
    csv, toml = edit(*base)
    (tmp_path / "d.csv").write_bytes(csv.encode("latin-1" if "é" in csv else "utf-8"))
    (tmp_path / "d.toml").write_text(toml)
    with pytest.raises(MoonrakerError, match=pattern) as e:
        load_one_wheel(tmp_path / "d.csv")
    assert "\n" not in str(e.value)


ONE_WHEEL_WARNED = [
    ("every row twice", twice, r"96 rows repeat earlier rows and were merged into them \(row 98 = row 2"),
    ("a few rows beyond the model's sinkage", deep_rows(3),
     r"3 of 96 rows are beyond what the model solves and are left out .*row 2: sinkage 0\.108 m = 1\.2 ×"),
    ("cut inside the last value", cut_inside_last_value, r"row 97, column 'sinkage_m_sd': 0\.0 has fewer decimals .*cut "
                                                          r"short inside this value"),
    ("no line end", lambda c, t: (c.rstrip("\n"), t), r"the last line \(row 97\) has no line end"),
]


@pytest.mark.parametrize("edit, pattern", [pytest.param(e, p, id=i) for i, e, p in ONE_WHEEL_WARNED])
def test_suspicious_one_wheel_data_is_read_with_a_warning(tmp_path, base, edit, pattern):
    csv, toml = edit(*base)
    (tmp_path / "d.csv").write_text(csv)
    (tmp_path / "d.toml").write_text(toml)
    d = load_one_wheel(tmp_path / "d.csv")
    assert any(__import__("re").search(pattern, w) for w in d.warnings), d.warnings


def test_duplicated_rows_are_merged_unless_kept_and_out_of_domain_rows_listed(tmp_path, base):
    """Merged, the rows are the original 96 (the error bars do not shrink by √2); kept, all 192
    and a warning that says what that costs. Rows beyond the model are listed with the reason."""
    csv, toml = twice(*deep_rows(2)(*base))
    (tmp_path / "d.csv").write_text(csv)
    (tmp_path / "d.toml").write_text(toml)
    merged = load_dataset(tmp_path / "d.csv")
    kept = load_dataset(tmp_path / "d.csv", keep_duplicates=True)
    assert len(merged) == 94 and len(merged.duplicates) == 96 and all(d["merged"] for d in merged.duplicates)
    assert len(kept) == 188 and "kept (keep_duplicates)" in " ".join(kept.warnings)
    assert [e["row"] for e in merged.excluded] == [2, 3]
    assert merged.excluded[0]["column"] == "sinkage_m" and "1.2 × the radius" in merged.excluded[0]["reason"]


MANIFEST = ONE_RUN + """[[run]]
file = "r2.csv"
slope_deg = 20.0
heading_deg = 10.0
speed_m_s = 0.03
"""
RUN1 = "time_s,x_m,y_m,yaw_deg\n0,0,0,0.00\n1,0.03,-0.001,0.10\n2,0.06,-0.002,0.20\n3,0.09,-0.003,0.30\n"
RUN2 = "time_s,x_m,y_m,yaw_deg\n0,0,0,10\n1,0.029,0.004,10.2\n2,0.058,0.008,10.4\n3,0.087,0.012,10.6\n"
SAME = MANIFEST.replace("slope_deg = 20.0\nheading_deg = 10.0", "slope_deg = 10.0\nheading_deg = 0.0")
OMEGA = "time_s,x_m,y_m,yaw_deg,omega_1_rad_s,omega_2_rad_s,omega_3_rad_s,omega_4_rad_s\n"


def _rates(w, speed=0.03):
    return OMEGA + "".join(f"{t},{speed * t:.4g},0,0,{w},{w},{w},{w}\n" for t in range(4))


TRAVERSE_REFUSED = [
    ("slopes in radians", lambda m, a, b: (m.replace("10.0", "0.1745").replace("20.0", "0.349"), a, b),
     r"manifest\.toml: all \[\[run\]\] slope_deg values are within ±1\.6: they look like radians \(0\.349 rad = 20"),
    ("speed in cm/s", lambda m, a, b: (m.replace("speed_m_s = 0.03", "speed_m_s = 3", 1), a, b),
     r"#1: speed_m_s = 3 m/s is outside .*: cm/s\? \(3 cm/s = 0\.03 m/s\)"),
    ("wheel rate in deg/s", lambda m, a, b: (m.replace("speed_m_s = 0.03", "wheel_rate_rad_s = 20", 1), a, b),
     r"#1: wheel_rate_rad_s = 20 rad/s turns a rim of radius 0\.109\d* m at 2\.18 m/s, faster than the 1 m/s .*deg/s\?"),
    ("wheel rate in rpm", lambda m, a, b: (m.replace("speed_m_s = 0.03", "wheel_rate_rad_s = 60", 1), a, b),
     r"wheel_rate_rad_s = 60 rad/s turns .*rpm\? \(.*60 rpm = 6\.283 rad/s"),
    ("logged rates in deg/s", lambda m, a, b: (m, _rates(17.2), b),
     r"r1\.csv, row 2, column 'omega_1_rad_s': wheel rate 17\.2 rad/s turns .*17\.2 deg/s = 0\.3002 rad/s"),
    ("heading in radians", lambda m, a, b: (m.replace("heading_deg = 10.0", "heading_deg = 0.1745"), a, b),
     r"r2\.csv, row 2, column 'yaw_deg': yaw starts at 10 deg for heading_deg = 0\.1745 .*the heading looks like radians"),
    ("yaw in radians", lambda m, a, b: (m, a, b.replace(",10\n", ",0.1745\n").replace(",10.2\n", ",0.178\n")),
     r"r2\.csv, row 2, column 'yaw_deg': yaw starts at 0\.1745 for heading_deg = 10: it looks like radians"),
    ("positions in mm", lambda m, a, b: (m, a.replace(",0.03,", ",30,").replace(",0.06,", ",60,").replace(",0.09,", ",90,"), b),
     r"r1\.csv, row 3, column 'x_m': jumps of more than 5 m between samples: units clearly off \(mm\?\)"),
    ("positions in cm", lambda m, a, b: (m, a.replace(",0.03,", ",3,").replace(",0.06,", ",6,").replace(",0.09,", ",9,"), b),
     r"r1\.csv, column 'x_m': the positions travel 9 m in 3 s, over 10 times .*\(cm, mm\? or the time in minutes\?\)"),
    ("time in ms", lambda m, a, b: (m, a.replace("\n3,", "\n9000,"), b), r"run of 9000 s, longer .*milliseconds\?"),
    ("time in minutes", lambda m, a, b: (m, a.replace("\n1,", "\n0.0167,").replace("\n2,", "\n0.0333,").replace(
        "\n3,", "\n0.05,"), b), r"the positions travel .* or the time in minutes\?"),
    ("right wheels' rates mirrored", lambda m, a, b: (m, _rates(0.3).replace(",0.3,0.3\n", ",-0.3,-0.3\n"), b),
     r"r1\.csv, column 'omega_3_rad_s': the left and right wheels turn with opposite signs in 100 % .*flip the signs of "
     r"the right \(3, 4\) wheels"),
    ("a byte that is not UTF-8", lambda m, a, b: (m, a.replace("\n2,", "\n2é,"), b),
     r"r1\.csv, row 4, column 'time_s': byte 0xe9 is not UTF-8"),
    ("a run cut between fields", lambda m, a, b: (m, a.rstrip("\n")[:-5], b), r"r1\.csv, row 5: 3 values for 4 columns; "
                                                                             r"the file ends inside this line"),
]


def _write_traverse(folder, manifest, run1, run2):
    folder.mkdir(exist_ok=True)
    (folder / "manifest.toml").write_text(manifest)
    for name, text in (("r1.csv", run1), ("r2.csv", run2)):
        (folder / name).write_bytes(text.encode("latin-1" if "é" in text else "utf-8"))
    return folder


@pytest.mark.parametrize("edit, pattern", [pytest.param(e, p, id=i) for i, e, p in TRAVERSE_REFUSED])
def test_bad_traverse_data_is_refused_with_its_unit(tmp_path, edit, pattern):
    folder = _write_traverse(tmp_path / "t", *edit(MANIFEST, RUN1, RUN2))
    with pytest.raises(MoonrakerError, match=pattern) as e:
        load_traverse(folder)
    assert "\n" not in str(e.value)


TRAVERSE_WARNED = [
    ("a run given twice", lambda m, a, b: (SAME, a, a), r"1 runs repeat earlier runs sample for sample and were merged"),
    ("one file copied for another run", lambda m, a, b: (m.replace("heading_deg = 10.0", "heading_deg = 0.0"), a, a),
     r"runs r1\.csv and r2\.csv have the same samples though the manifest gives them other conditions"),
    ("a sample logged twice", lambda m, a, b: (m, a.replace("2,0.06,-0.002,0.20\n", "2,0.06,-0.002,0.20\n" * 2), b),
     r"r1\.csv: 1 samples repeat another sample exactly and were merged into it \(row 5 = row 4\)"),
    ("a run cut inside its last value", lambda m, a, b: (m, a.rstrip("\n")[:-1], b),
     r"r1\.csv, row 5, column 'yaw_deg': 0\.3 has fewer decimals than every other row's \(2 or more\)"),
    ("rims 57 × faster than the rover: deg/s", lambda m, a, b: (m.replace("speed_m_s = 0.03", "speed_m_s = 0.006", 1),
                                                                  _rates(2.63, speed=0.005), b), r"the rates in deg/s\?"),
]


@pytest.mark.parametrize("edit, pattern", [pytest.param(e, p, id=i) for i, e, p in TRAVERSE_WARNED])
def test_suspicious_traverse_data_is_read_with_a_warning(tmp_path, edit, pattern):
    import re

    d = load_traverse(_write_traverse(tmp_path / "t", *edit(MANIFEST, RUN1, RUN2)))
    assert any(re.search(pattern, w) for w in d.warnings), d.warnings


def test_a_traverse_run_given_twice_is_kept_on_request(tmp_path):
    folder = _write_traverse(tmp_path / "t", SAME, RUN1, RUN1)
    assert len(load_traverse(folder).runs) == 1
    kept = load_traverse(folder, keep_duplicates=True)
    assert len(kept.runs) == 2 and kept.duplicates[0] == {"run": "r2.csv", "repeats": "r1.csv", "merged": False}


@pytest.fixture
def home(tmp_path, monkeypatch):
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    return tmp_path / "home"


def _cli(capsys, *argv):
    rc = main(list(argv))
    out = capsys.readouterr()
    return rc, out.out, out.err


COMMANDS_REFUSED = [
    # (id, arguments ({t}: the test's folder), stderr fragment, a path that must not exist afterwards)
    ("sweep with speed 0", ["sweep", "--slope", "0", "--speed", "0", "--out", "{t}/sw"],
     r"--speed = 0 m/s is outside the valid range \(0, 1\] m/s", "sw"),
    ("sweep on an unknown soil", ["sweep", "--slope", "0", "--soil", "nosuch", "--out", "{t}/sw"],
     r"unknown soil set 'nosuch'", "sw"),
    ("sweep with speeds in cm/s", ["sweep", "--slope", "0", "--out", "{t}/sw", "--speed", "3,6"],
     r"--speed = 3 m/s is outside the valid range \(0, 1\] m/s: cm/s\? mm/s\? \(3 cm/s = 0\.03 m/s", "sw"),
    ("run with a speed in cm/s", ["run", "--speed", "3", "--out", "{t}/new/x.csv"], r"cm/s\?", "new"),
    ("run writing into a new folder on an unknown soil", ["run", "--soil", "nosuch", "--out", "{t}/new/x.csv"],
     r"unknown soil set 'nosuch'", "new"),
    ("run --rrd into /proc", ["run", "--duration", "1", "--rrd", "/proc/x.rrd"],
     r"cannot write in the folder /proc \(the folder does not hold new files: a virtual file system", None),
    ("sensitivity with an unknown parameter", ["sensitivity", "--params", "nosuch", "--out", "{t}/sens"],
     r"nosuch", "sens"),
]


@pytest.mark.parametrize("argv, pattern, absent", [pytest.param(a, p, x, id=i) for i, a, p, x in COMMANDS_REFUSED])
def test_a_refused_command_says_why_in_one_line_and_writes_nothing(tmp_path, capsys, home, argv, pattern, absent):
    import re

    rc, _, err = _cli(capsys, *[a.replace("{t}", str(tmp_path)) for a in argv])
    assert rc == 2 and re.search(pattern, err), err
    assert len(err.strip().splitlines()) == 1, err
    assert absent is None or not (tmp_path / absent).exists()


def test_angles_a_user_lists_in_radians_are_said(tmp_path):
    """A list of slopes or headings on the command line that all lie within ±1.6° looks like
    radians: possible (gentle slopes) but said, once, as a notice."""
    from moonraker_mj.compensate import check_slopes
    from moonraker_mj.errors import MoonrakerNotice

    with pytest.warns(MoonrakerNotice, match=r"--slopes: every angle is within ±1\.6 deg; .*0\.349, would be 20 deg"):
        check_slopes([0.0, 0.1745, 0.349])
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", MoonrakerNotice)
        check_slopes([0.0, 10.0, 20.0])  # degrees: no notice


def test_wheel_rates_share_the_speed_cap(tmp_path, capsys, home):
    """20 "rad/s" (deg/s meant) ran at about 2 m/s while --speed stops at 1 m/s: every given rate is
    now held to the rim speed of that cap, the unit named, in the library and on the command line."""
    from moonraker_mj.sim import RunConfig

    for kw in ({"wheel_rate": 20.0}, {"turn_rate": 20.0, "turn": "spot"},
               {"wheel_rate_profile": ((0.0, 20.0, 20.0, 20.0, 20.0),)}):
        with pytest.raises(MoonrakerError, match=r"20 rad/s turns a rim of radius 0\.109\d* m at 2\.18 m/s.*deg/s\?"):
            RunConfig(**kw).validate()
    assert RunConfig(wheel_rate=9.0).validate().wheel_rate == 9.0  # 0.98 m/s at the rim
    f = tmp_path / "rates.csv"
    f.write_text("time_s,omega_1_rad_s,omega_2_rad_s,omega_3_rad_s,omega_4_rad_s\n0,20,20,20,20\n2,20,20,20,20\n")
    rc, _, err = _cli(capsys, "run", "--wheel-rates", str(f), "--duration", "1")
    assert rc == 2 and "rates.csv, row 2, column 'omega_1_rad_s': wheel rate 20 rad/s" in err


def test_an_interrupted_sweep_says_so_on_stderr(tmp_path, capsys, home, monkeypatch):
    import moonraker_mj.batch as batch

    def interrupted(*a, **k):
        return {"out": str(tmp_path), "cases": 5, "skipped": 0, "ran": 2, "finished": 2, "interrupted": True,
                "wall_s": 1.0, "summary_csv": str(tmp_path / "summary.csv")}

    monkeypatch.setattr(batch, "sweep", interrupted)
    rc, out, err = _cli(capsys, "sweep", "--slope", "0", "--out", str(tmp_path / "sw"))
    assert rc == 130 and out == "" and err.startswith("sweep interrupted: 2/5 cases finished")


def test_a_user_set_with_a_built_in_name_stops_no_unrelated_command(tmp_path, capsys, home):
    """A user soil/toyoura.toml used to make even a plain `moonraker wheel` or `run` fail: a
    command's default now means the built-in set, with a one-line notice naming the ignored file;
    the name typed by the user is refused with the exact file named."""
    (home / "soil").mkdir(parents=True)
    (home / "soil" / "toyoura.toml").write_text("not even TOML [")
    rc, out, err = _cli(capsys, "wheel", "--load", "10")
    assert rc == 0 and "toyoura / pfm2" in out
    assert err.strip() == (f"moonraker wheel: notice: the user soil set {home / 'soil' / 'toyoura.toml'} has the name of "
                           "the built-in set 'toyoura' and is not used (the default is the built-in set; rename the file "
                           "to use it by its new name)")
    rc, _, err = _cli(capsys, "wheel", "--load", "10", "--soil", "toyoura")
    assert rc == 2 and f"user soil set {home / 'soil' / 'toyoura.toml'} shadows the built-in set 'toyoura'" in err


def test_a_set_file_that_is_not_utf8_is_named_by_its_line(tmp_path, capsys):
    f = tmp_path / "mine.toml"
    f.write_bytes('kind = "literature"\n# sable de Fontainebleau, café\n[values]\n'.encode("latin-1"))
    rc, _, err = _cli(capsys, "wheel", "--soil", str(f), "--load", "10")
    assert rc == 2 and err.strip() == f"moonraker wheel: error: {f}, row 2: byte 0xe9 is not UTF-8 text: save the file as UTF-8"


def test_a_home_variable_that_is_a_file_is_said(tmp_path, capsys, monkeypatch):
    f = tmp_path / "afile"
    f.write_text("x")
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(f))
    rc, out, _ = _cli(capsys, "sets", "--kind", "soil")
    assert rc == 0 and out.startswith(f"BAD  MOONRAKER_MJ_HOME={f} is a file, not a folder: no user sets are read")
    rc, _, err = _cli(capsys, "wheel", "--load", "10", "--soil", "mine")
    assert rc == 2 and f"unknown soil set 'mine'" in err and f"(MOONRAKER_MJ_HOME={f} is a file, not a folder" in err


def test_a_bad_unit_dataset_writes_no_set(tmp_path, capsys, base):
    """Loads in kg were fitted and written as a named soil set (k × 0.105, c 891 Pa): now the
    reader refuses them, and diagnose leaves the sets folder as it was (not even created)."""
    csv, toml = scale("load_N", 1 / G)(*base)
    (tmp_path / "d.csv").write_text(csv)
    (tmp_path / "d.toml").write_text(toml)
    rc, _, err = _cli(capsys, "diagnose", str(tmp_path / "d"), "--sets-dir", str(tmp_path / "sets"), "--quiet")
    assert rc == 2 and "loads in kg" in err and not (tmp_path / "sets").exists()


def test_the_diagnosis_reports_the_warnings_and_the_rows_left_out(tmp_path, capsys, base):
    """Every row twice and two rows beyond the model: diagnosed on the 94 rows the model solves,
    the merge and the rows left out said in the summary, the JSON (``warnings``, ``rows_read``,
    ``rows_out_of_domain``, ``duplicates``) and the report, and carried by the fitted set; the
    merged rows do not shrink the cohesion's error bar (± 10 Pa, not ± 7)."""
    from moonraker_mj.parameters import load_soil

    csv, toml = twice(*deep_rows(2)(*base))
    (tmp_path / "d.csv").write_text(csv)
    (tmp_path / "d.toml").write_text(toml)
    sets, report = tmp_path / "sets", tmp_path / "report"
    rc, out, _ = _cli(capsys, "diagnose", str(tmp_path / "d"), "--sets-dir", str(sets), "--report", str(report),
                      "--quiet", "--max-causes", "1")
    assert rc == 0
    assert out.startswith("d (one_wheel, 94 rows of 192 read;")
    assert "  warning: " in out and "rows repeat earlier rows and were merged" in out and "left out of the fit" in out
    d = json.loads((report / "diagnosis.json").read_text())
    assert d["rows"] == 94 and d["rows_read"] == 192 and len(d["duplicates"]) == 96
    assert [e["row"] for e in d["rows_out_of_domain"]] == [2, 3] and len(d["warnings"]) == 2
    assert d["cause"] == "cohesion" and 8 < d["fitted"]["c"]["stderr"] < 13
    md = (report / "report.md").read_text()
    assert "**Rows left out** (2 of 192" in md and "**Warnings about the data:**" in md
    fitted = load_soil(d["extended_set"]["soil_path"])
    assert fitted.meta.fit["warnings"] == d["warnings"]
    assert np.isfinite(fitted.values.c)
