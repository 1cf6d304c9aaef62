"""Speed benchmark: force-table build, direct wheel evaluation, simulation against bare mj_step.

    python scripts/bench.py [--repeats 3] [--out bench.json]

The machine is shared and noisy: the simulation is timed side by side with bare ``mj_step``
on the same model, interleaved, and reported as a ratio (median of the repeats); absolute
numbers are context. Prints one JSON object (and writes it to --out if given).

Keys: table_build_s, table_points, table_points_per_s, interpolation_error_max (per output,
fraction of W / W·r / r on the traverse region), direct_eval_4_wheels_ms (cold and warm
start), sim_rtf, bare_mj_step_rtf, sim_to_bare_ratio, direct_rtf, traverse_60s_wall_s,
compensate_5_slopes_wall_s (the whole five-slope compensation with manoeuvres);
six_wheel_sim_to_bare_ratio (Sojourner, table mode, against bare mj_step of its model),
heightfield_to_plane_ratio (Moonraker on ramp:20 against the tilted plane of 20°, the same
traverse), user_loop_to_compiled_ratio and user_loop_apply_us (a Python loop calling
``Terrain.apply`` between mj_step1 and mj_step2, against the compiled loop, same model);
first_run_cold_s (``moonraker run`` in a new process with empty numba and force-table caches, as
after ``pip install``: the package's shipped table is used), first_run_cold_without_shipped_table_s
(the same with ``--table-dir`` an empty folder: the table is built, as for a soil or rover whose
table does not ship), first_run_warm_s (both caches filled), each with its CPU seconds
(``*_cpu_s``, the figure freer of the machine's load) and the 1-minute load before it (``*_load``).

coupling_split (Moonraker and Sojourner, 20°, thread CPU time, interleaved): the compiled loop, a
minimal compiled loop that only writes MuJoCo's inputs (``xfrc_applied``, ``qfrc_applied``, ``ctrl``,
``dof_damping``) recorded step by step from the coupled run and replayed, so MuJoCo does the same work
on the same trajectory (checked: the same final state to the bit), and bare ``mj_step`` from the same
state: ``*_own_us`` = loop − replay is the coupling's own cost, ``*_mujoco_extra_us`` = replay − bare
MuJoCo's different work; ``*_to_bare_ratio_cpu`` is bare over loop.
"""

from __future__ import annotations

import math
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from inspect import signature
from unittest import mock

import mujoco
import numba as nb
import numpy as np

from moonraker_mj import benchmarks
from moonraker_mj.forcetable import get_table
from moonraker_mj.sim import RunConfig, Terrain, rover_slip_radius, simulate
from moonraker_mj.sim import _mujoco_c as C
from moonraker_mj.sim import loop as L
from moonraker_mj.sim import run as R
from moonraker_mj.sim.run import open_loop_rate
from moonraker_mj.sim.scene import load_scene, place_rover
from moonraker_mj.terramechanics import WheelSoilModel
from moonraker_mj.terramechanics import kernel as K


@nb.njit(cache=True)
def _direct_four_wheels(P, n, warm, out):
    """n evaluations of four wheels (velocity form, sinkage solved), as in the simulator."""
    h = np.zeros(4)
    acc = 0.0
    for k in range(n):
        for w in range(4):
            W = 14.0 + 2.0 * w + 0.05 * (k % 11)  # loads change a little every step
            K.point_velocity(P, 0.024 + 1e-4 * w, -0.01 + 1e-4 * (k % 5), 0.3, W, h[w] if warm else 0.0, 2e-3,
                             out)
            h[w] = out[K.I_H]
            acc += out[K.I_FX]
    return acc


def bench_table(repeats):
    times = []
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            table, _, _ = get_table("toyoura", "pfm2", "b0", directory=d, progress=False)
            times.append(table.meta["build_s"])
            wall = time.perf_counter() - t0
    err = {k: v["max"] for k, v in table.meta["interpolation_error"]["error"].items()}
    b = statistics.median(times)
    return {"table_build_s": b, "table_build_and_check_wall_s": wall, "table_points": table.grid.points,
            "table_points_per_s": table.grid.points / b, "interpolation_error_max": err,
            "interpolation_region": table.meta["interpolation_error"]["region"]}


def bench_direct(n=4000):
    m = WheelSoilModel("toyoura", "pfm2", "b0")
    out = np.zeros(K.NOUT)
    _direct_four_wheels(m.params, 10, True, out)  # compile / load
    res = {}
    for warm in (False, True):
        t0 = time.perf_counter()
        _direct_four_wheels(m.params, n, warm, out)
        res["warm" if warm else "cold"] = (time.perf_counter() - t0) / n * 1e3
    return {"direct_eval_4_wheels_ms": res["warm"], "direct_eval_4_wheels_cold_ms": res["cold"]}


def _sim_and_bare(cfg, scene, repeats, wheel_rate, also=None):
    """(sim RTFs, bare mj_step RTFs, ``also()``'s values): the run of ``cfg`` and bare mj_step of the
    same model over the same simulated time, interleaved."""
    n = int(round(cfg.duration / cfg.dt))
    sim, bare, extra = [], [], []
    for _ in range(repeats):
        place_rover(scene, 0.0, 0.03, wheel_rate)
        t0 = time.perf_counter()
        mujoco.mj_step(scene.model, scene.data, nstep=n)
        bare.append(cfg.duration / (time.perf_counter() - t0))
        sim.append(simulate(cfg).summary["rtf"])
        if also:
            extra.append(also())
    return sim, bare, extra


def bench_sim(repeats, duration=60.0):
    cfg = RunConfig(slope_deg=20.0, duration=duration)
    simulate(cfg, duration=1.0)  # table and compiled loop ready
    sim, bare, direct = _sim_and_bare(cfg, load_scene(math.radians(20.0)), repeats, 0.3,
                                      lambda: simulate(cfg, direct=True, duration=duration / 4).summary["rtf"])
    s, b = statistics.median(sim), statistics.median(bare)
    return {"sim_rtf": s, "bare_mj_step_rtf": b, "sim_to_bare_ratio": s / b, "direct_rtf": statistics.median(direct),
            "traverse_60s_wall_s": duration / s, "sim_rtf_all": sim, "bare_rtf_all": bare,
            "bare_mj_step_us": 1e6 * cfg.dt / b, "sim_step_us": 1e6 * cfg.dt / s}


def bench_six_wheel(repeats, duration=20.0):
    """Sojourner (six wheels, rocker-bogie) in table mode against bare mj_step of its own model."""
    cfg = RunConfig(rover="sojourner", soil="jsme2005-regolith", slope_deg=20.0, duration=duration)
    simulate(cfg, duration=1.0)
    sim, bare, _ = _sim_and_bare(cfg, load_scene(math.radians(20.0), rover="sojourner"), repeats, 0.6)
    s, b = statistics.median(sim), statistics.median(bare)
    return {"six_wheel_sim_rtf": s, "six_wheel_bare_mj_step_rtf": b, "six_wheel_sim_to_bare_ratio": s / b,
            "six_wheel_sim_step_us": 1e6 * cfg.dt / s, "six_wheel_bare_step_us": 1e6 * cfg.dt / b}


def bench_heightfield(repeats, duration=20.0):
    """Moonraker on the heightfield ramp:20 (vertical gravity) against the tilted plane of 20°."""
    plane = RunConfig(slope_deg=20.0, duration=duration)
    grids = {"ramp": RunConfig(slope_deg=0.0, terrain="ramp:20", duration=duration),
             "bump": RunConfig(slope_deg=0.0, terrain="bump:0.05,0.4", duration=duration)}
    for c in (plane, *grids.values()):
        simulate(c, duration=1.0)
    out = {k: [] for k in ("plane", *grids)}
    for _ in range(repeats):
        out["plane"].append(simulate(plane).summary["rtf"])
        for k, c in grids.items():
            out[k].append(simulate(c).summary["rtf"])
    med = {k: statistics.median(v) for k, v in out.items()}
    return {"plane_rtf": med["plane"], "heightfield_ramp_rtf": med["ramp"], "heightfield_bump_rtf": med["bump"],
            "heightfield_to_plane_ratio": med["ramp"] / med["plane"], "heightfield_bump_to_plane_ratio": med["bump"] / med["plane"]}


def _user_loop(rover, soil, n):
    """(wall of n Python steps mj_step1 + Terrain.apply + mj_step2, wall of n apply calls alone) [s]."""
    cfg = RunConfig(rover=rover, soil=soil, slope_deg=20.0)
    scene = load_scene(math.radians(20.0), rover=rover)
    m, d = scene.model, scene.data
    terrain = Terrain(m, rover=rover, soil=soil)
    rate = open_loop_rate(cfg, rover_slip_radius(rover))
    place_rover(scene, 0.0, cfg.speed, rate)
    acts = [w.actuator for w in scene.wheels]
    terrain.step(m, d, 10)  # bind and warm up
    t0 = time.perf_counter()
    for _ in range(n):
        d.ctrl[acts] = rate
        mujoco.mj_step1(m, d)
        terrain.apply(m, d)
        mujoco.mj_step2(m, d)
    loop = time.perf_counter() - t0
    mujoco.mj_step1(m, d)
    t0 = time.perf_counter()
    for _ in range(n):
        terrain.apply(m, d)
    return loop, time.perf_counter() - t0


def bench_user_loop(repeats, n=5000):
    """The coupling from a Python loop (Terrain.apply) against the compiled loop, same model."""
    out = {}
    for rover, soil in (("moonraker", "toyoura"), ("sojourner", "jsme2005-regolith")):
        cfg = RunConfig(rover=rover, soil=soil, slope_deg=20.0, duration=n * 1e-3)
        simulate(cfg, duration=1.0)
        loops, applies, compiled = [], [], []
        for _ in range(repeats):
            loop, apply = _user_loop(rover, soil, n)
            loops.append(loop / n)
            applies.append(apply / n)
            compiled.append(simulate(cfg).summary["wall_s"] / n)
        lo, ap, co = (statistics.median(v) for v in (loops, applies, compiled))
        out.update({f"user_loop_{rover}_step_us": 1e6 * lo, f"user_loop_{rover}_apply_us": 1e6 * ap,
                    f"compiled_{rover}_step_us": 1e6 * co, f"user_loop_{rover}_to_compiled_ratio": lo / co})
    out["user_loop_apply_us"] = out["user_loop_moonraker_apply_us"]
    out["user_loop_to_compiled_ratio"] = out["user_loop_moonraker_to_compiled_ratio"]
    return out


@nb.njit(cache=True, nogil=True)
def _replay(mp, dp, n, xfrc, qfrc, ctrl, dof_damping, X, Q, U, D):
    """n steps of mj_step1, MuJoCo's inputs of step k (X, Q, U, D) written, mj_step2: the coupled
    loop's trajectory without the coupling."""
    for k in range(n):
        C.mj_step1(mp, dp)
        for b in range(xfrc.shape[0]):
            for c in range(6):
                xfrc[b, c] = X[k, b, c]
        for j in range(qfrc.shape[0]):
            qfrc[j] = Q[k, j]
            dof_damping[j] = D[k, j]
        for a in range(ctrl.shape[0]):
            ctrl[a] = U[k, a]
        C.mj_step2(mp, dp)


def _captured_loop(cfg):
    """(scene, the compiled loop's arguments by name) of ``simulate(cfg)``'s last loop call, the
    scene at the run's end: simulate's own setup, taken by wrapping what it calls."""
    got = {}
    assemble, loop = R.assemble, L.simulate_loop

    def grab_assembly(*a, **k):
        got["asm"] = assemble(*a, **k)
        return got["asm"]

    def grab_args(*a):
        got["args"] = signature(loop.py_func).bind(*a).arguments
        return loop(*a)

    with mock.patch.object(R, "assemble", grab_assembly), mock.patch.object(L, "simulate_loop", grab_args):
        simulate(cfg)
    return got["asm"].scene, dict(got["args"])


def _record_inputs(m, d, args, n):
    """MuJoCo's inputs at each of n loop steps (run one step a call), as the replay takes them."""
    X, Q = np.zeros((n, m.nbody, 6)), np.zeros((n, m.nv))
    U, D = np.zeros((n, m.nu)), np.zeros((n, m.nv))
    one = {**args, "n_steps": 1, "rec": np.zeros((2, args["rec"].shape[1]))}
    for k in range(n):
        one["t0"] = args["t0"] + k * args["cp"][L.CP_DT]
        status, _, _ = L.simulate_loop(*one.values())
        if status != L.OK:
            raise RuntimeError(f"coupling split: the recorded run stopped ({L.STATUS_NAMES[status]})")
        X[k], Q[k], U[k], D[k] = d.xfrc_applied, d.qfrc_applied, d.ctrl, m.dof_damping
    return X, Q, U, D


def coupling_split(rover, soil, repeats, seconds=10.0):
    """The compiled loop, the replay of its inputs and bare mj_step over ``seconds`` from one state
    (1 s into a 20° traverse), thread CPU time, interleaved: per-step µs (medians) and ratios (the
    median of the repeats' ratios, and ``*_min`` from the fastest of each: the least disturbed by
    other work on a shared machine)."""
    cfg = RunConfig(rover=rover, soil=soil, slope_deg=20.0, duration=1.0)
    sc, args = _captured_loop(cfg)
    m, d = sc.model, sc.data
    n = int(round(seconds / cfg.dt))
    start = (mujoco.MjData(m), m.dof_damping.copy(), args["ws"].copy(), args["st"].copy())
    mujoco.mj_copyData(start[0], m, d)

    def restore():
        mujoco.mj_copyData(d, m, start[0])
        m.dof_damping[:], args["ws"][:], args["st"][:] = start[1:]

    restore()
    inputs = _record_inputs(m, d, args, n)
    q_end = d.qpos.copy()
    args.update(n_steps=n, rec=np.zeros((n // args["rec_every"] + 2, args["rec"].shape[1])))
    runs = {"loop": lambda: L.simulate_loop(*args.values()),
            "replay": lambda: _replay(m._address, d._address, n, d.xfrc_applied, d.qfrc_applied, d.ctrl,
                                      m.dof_damping, *inputs),
            "bare": lambda: mujoco.mj_step(m, d, nstep=n)}
    t = {k: [] for k in runs}
    same = True
    for _ in range(repeats):
        for k, run in runs.items():
            restore()
            if k == "bare":  # no soil: no wrenches, the model's own damping
                d.xfrc_applied[:], d.qfrc_applied[:] = 0.0, 0.0
                m.dof_damping[:] = args["model_damping"]
            c0 = time.thread_time()
            run()
            t[k].append(1e6 * (time.thread_time() - c0) / n)
            same = same and (k == "bare" or np.array_equal(d.qpos, q_end))
    us = {k: statistics.median(v) for k, v in t.items()}
    ratio = statistics.median(b / lo for b, lo in zip(t["bare"], t["loop"]))
    return {f"{rover}_loop_step_us": us["loop"], f"{rover}_replay_step_us": us["replay"],
            f"{rover}_bare_step_us": us["bare"], f"{rover}_own_us": us["loop"] - us["replay"],
            f"{rover}_mujoco_extra_us": us["replay"] - us["bare"], f"{rover}_to_bare_ratio_cpu": ratio,
            f"{rover}_replay_to_bare_ratio_cpu": statistics.median(b / r for b, r in zip(t["bare"], t["replay"])),
            f"{rover}_replay_same_trajectory": bool(same),
            f"{rover}_own_us_min": min(t["loop"]) - min(t["replay"]), f"{rover}_to_bare_ratio_cpu_min":
            min(t["bare"]) / min(t["loop"]), f"{rover}_repeats": repeats}


def bench_coupling_split(repeats, seconds=10.0):
    """:func:`coupling_split` for Moonraker and Sojourner, with the load average."""
    out = {"split_load_average_1min": os.getloadavg()[0], "split_seconds": seconds}
    out.update(coupling_split("moonraker", "toyoura", max(repeats, 5), seconds))
    out.update(coupling_split("sojourner", "jsme2005-regolith", max(repeats, 5), seconds))
    return {"coupling_split": out}


def _run_command(env, *args) -> tuple:
    """(wall, CPU, 1-min load before) of one ``moonraker run --json`` in a new process with ``env``."""
    load = os.getloadavg()[0]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, "-m", "moonraker_mj", "run", "--json", *args], env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime), load


def bench_first_run(repeats):
    """The default ``moonraker run`` after ``pip install`` (fresh numba and table caches: the shipped
    table is found, the loop compiles), the same without the shipped table (``--table-dir`` an
    empty folder: the kernel compiles and the table is built too), and warm (both caches filled);
    the medians of ``repeats`` fresh cache folders."""
    res = {k: [] for k in ("cold", "cold_without_shipped_table", "warm")}
    for _ in range(repeats):
        with tempfile.TemporaryDirectory() as nb_dir, tempfile.TemporaryDirectory() as tab_dir:
            env = {**os.environ, "NUMBA_CACHE_DIR": nb_dir, "MOONRAKER_MJ_TABLES": tab_dir}
            res["cold"].append(_run_command(env))
            res["warm"].append(_run_command(env))
            with tempfile.TemporaryDirectory() as nb2, tempfile.TemporaryDirectory() as own:
                res["cold_without_shipped_table"].append(_run_command({**env, "NUMBA_CACHE_DIR": nb2},
                                                                      "--table-dir", own))
    out = {}
    for k, v in res.items():
        out[f"first_run_{k}_s"] = statistics.median(w for w, _, _ in v)
        out[f"first_run_{k}_cpu_s"] = statistics.median(c for _, c, _ in v)
        out[f"first_run_{k}_load"] = statistics.median(ld for _, _, ld in v)
    out["load_average_1min"] = os.getloadavg()[0]
    return out


def bench_compensate():
    from moonraker_mj.compensate import compensate

    t0 = time.perf_counter()
    r = compensate([0, 5, 10, 15, 20])
    return {"compensate_5_slopes_wall_s": time.perf_counter() - t0,
            "compensate_gamma0_deg": r["gamma0_deg"], "compensate_residual_pct": r["residual_side_slip_pct"],
            "compensate_runs": sum(len(row[k]["history"]) + 1 for row in r["per_slope"] for k in row
                                   if isinstance(row[k], dict) and "history" in row[k])}


def main(argv=None) -> int:
    ap = benchmarks.parser(__doc__)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--skip-compensate", action="store_true", help="skip the 45 s compensation benchmark")
    ap.add_argument("--skip-first-run", action="store_true", help="skip the cold first runs (about half a minute each)")
    ap.add_argument("--only-split", action="store_true", help="only the coupling split (about 30 s)")
    ap.add_argument("--split-seconds", type=float, default=10.0,
                    help="simulated seconds of each timed run of the split (shorter runs, more repeats: more of "
                         "them undisturbed on a busy machine)")
    args = ap.parse_args(argv)
    out = {"machine": benchmarks.machine()}
    split = ("coupling split", lambda: bench_coupling_split(args.repeats, args.split_seconds))
    jobs = [("table", lambda: bench_table(args.repeats)), ("direct", bench_direct),
            ("sim", lambda: bench_sim(args.repeats)), split, ("six-wheel", lambda: bench_six_wheel(args.repeats)),
            ("heightfield", lambda: bench_heightfield(args.repeats)), ("user loop", lambda: bench_user_loop(args.repeats))]
    if args.only_split:
        jobs = [split]
    elif not args.skip_first_run:
        jobs.append(("first run", lambda: bench_first_run(1)))
    if not (args.skip_compensate or args.only_split):
        jobs.append(("compensate", bench_compensate))
    for name, fn in jobs:
        print(f"bench: {name} ...", file=sys.stderr)
        out.update(fn())
    return benchmarks.finish(out, args.out)


if __name__ == "__main__":
    sys.exit(main())
