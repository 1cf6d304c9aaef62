"""Many runs: batch = single runs bit for bit, resumable sweeps, uncertainty, sensitivity, Dask."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from moonraker_mj.batch import case_id, completed_cases, expand_grid, parse_values, run_batch, sweep
from moonraker_mj.cli import main
from moonraker_mj.sim import RunConfig, simulate
from moonraker_mj.uq import parse_vary, sensitivity, uncertainty

AXES = {"slope_deg": [0.0, 10.0, 20.0], "heading_deg": [-10.0, 10.0], "speed": [0.03, 0.1]}


def test_batch_is_bit_identical_to_single_runs():
    cfgs = [RunConfig(slope_deg=a, speed=v, duration=5.0) for a, v in ((0, 0.03), (15, 0.1), (20, 0.05))]
    cfgs.append(RunConfig(slope_deg=10, duration=5.0, direct=True))
    batch = run_batch(cfgs, workers=2, progress=False)
    for cfg, b in zip(cfgs, batch):
        alone = simulate(cfg)
        assert np.array_equal(alone.data, b.data)
        assert {k: v for k, v in alone.summary.items() if k not in ("wall_s", "rtf")} == \
               {k: v for k, v in b.summary.items() if k not in ("wall_s", "rtf")}


def test_grid_parsing_and_case_ids():
    assert parse_values("--slope", "0:20:5") == [0, 5, 10, 15, 20]
    assert parse_values("--heading", "-10:10:10") == [-10, 0, 10]
    assert parse_values("--speed", "0.03,0.1") == [0.03, 0.1]
    cfgs = expand_grid(RunConfig(duration=1), AXES)
    assert len(cfgs) == 12 and len({case_id(c) for c in cfgs}) == 12
    assert case_id(cfgs[3]) == case_id(expand_grid(RunConfig(duration=1), AXES)[3])  # stable
    assert case_id(RunConfig(duration=20)) == case_id(RunConfig(duration=20.0))  # int and float alike


def test_sweep_writes_cases_and_resumes_after_a_kill(tmp_path):
    out = tmp_path / "sw"
    cmd = [sys.executable, "-m", "moonraker_mj", "sweep", "--slope", "0:20:5", "--heading", "-10:10:10",
           "--speed", "0.03", "--duration", "20", "--out", str(out), "--workers", "1", "--quiet"]
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.time()
    while len(list((out / "runs").glob("*.csv.json"))) < 3 and time.time() - t0 < 120:
        time.sleep(0.05)
    os.kill(p.pid, signal.SIGKILL)  # harsher than Ctrl-C: files in flight must not count as done
    p.wait()
    first = completed_cases(out)
    assert 3 <= len(first) < 15
    res = sweep(RunConfig(duration=20, record_hz=10), {"slope_deg": parse_values("s", "0:20:5"),
                                         "heading_deg": parse_values("h", "-10:10:10"), "speed": [0.03]},
                out, workers=2, progress=False)
    assert res["cases"] == 15 and res["finished"] == 15 and res["skipped"] == len(first)
    rows = completed_cases(out)
    for cid, row in first.items():  # finished cases are kept as they were
        assert rows[cid] == row
    # a resumed case equals a fresh one
    again = simulate(expand_grid(RunConfig(duration=20, record_hz=10), {"slope_deg": [20.0], "heading_deg": [10.0],
                                                                        "speed": [0.03]})[0])
    summary = (out / "summary.csv").read_text().splitlines()
    assert len(summary) == 16
    cid = case_id(again.config)
    row = next(r for r in summary if r.startswith(cid))
    assert f"{again.summary['side_slip_m']}" in row


def test_uncertainty_with_zero_spread_is_the_nominal_run():
    base = RunConfig(slope_deg=15)
    res = uncertainty(base, dists=[parse_vary("phi=38:38deg"), parse_vary("c=0~0Pa")], n=4, distance=0.5)
    assert res["side_slip_m"]["std"] == 0.0
    assert res["side_slip_m"]["mean"] == res["nominal"]["side_slip_m"]
    res = uncertainty(base, dists=[parse_vary("phi=34:42deg")], n=8, distance=0.5, threshold=0.2)
    assert res["side_slip_m"]["std"] > 0 and 0 <= res["probability_exceed"] <= 1
    lo, hi = res["probability_exceed_95ci"]
    assert lo <= res["probability_exceed"] <= hi


def test_sensitivity_ranks_every_parameter(tmp_path):
    res = sensitivity(RunConfig(slope_deg=20), params=("a1", "phi", "c"), points=3, distance=0.5)
    assert set(res["ranking"]) == {"a1", "phi", "c"} and res["ranking"][0] == "phi"
    for d in res["parameters"].values():
        assert len(d["side_slip_m"]) == 3 and all(np.isfinite(d["side_slip_m"]))
    # more friction, less side slip
    phi = res["parameters"]["phi"]["side_slip_m"]
    assert phi[0] > phi[1] > phi[2]


def test_cli_sensitivity_and_uncertainty(tmp_path, capsys):
    rc = main(["sensitivity", "--params", "a0,kappa", "--points", "2", "--distance", "0.3", "--out",
               str(tmp_path / "s"), "--json", "--quiet"])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and len(d["plots"]) == 2 and all(os.path.getsize(p) > 5000 for p in d["plots"])
    rc = main(["uncertainty", "--vary", "phi=36:40deg", "--samples", "4", "--distance", "0.3", "--threshold",
               "0.1", "--json", "--quiet", "--plot", str(tmp_path / "env.png")])
    d = json.loads(capsys.readouterr().out)
    assert rc == 0 and d["samples"] == 4 and "probability_exceed" in d and os.path.getsize(d["plot"]) > 5000
    assert main(["uncertainty", "--samples", "4"]) == 2  # no distribution given
    assert "give the parameter distribution" in capsys.readouterr().err


@pytest.mark.slow
def test_distributed_sweep_equals_local(tmp_path):
    distributed = pytest.importorskip("distributed")
    axes = {"slope_deg": [5.0, 20.0], "heading_deg": [0.0, 10.0], "speed": [0.05]}
    base = RunConfig(duration=10)
    local = sweep(base, axes, tmp_path / "local", workers=2, progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        remote = sweep(base, axes, tmp_path / "remote", scheduler=cluster.scheduler_address, progress=False)
    assert local["finished"] == remote["finished"] == 4
    a, b = completed_cases(tmp_path / "local"), completed_cases(tmp_path / "remote")
    assert a.keys() == b.keys()
    for cid in a:
        ra = {k: v for k, v in a[cid].items() if k != "wall_s"}
        rb = {k: v for k, v in b[cid].items() if k != "wall_s"}
        assert ra == rb
        assert (tmp_path / "local" / "runs" / f"{cid}.csv").read_bytes() == \
               (tmp_path / "remote" / "runs" / f"{cid}.csv").read_bytes()
