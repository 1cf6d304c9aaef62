"""The report's figures: measured against simulated, before and after the extension and held out;
one-wheel outputs against slip (or rim speed) per slip angle, traverse trajectories."""

from __future__ import annotations

import numpy as np

from ..figures import pyplot, save_png


def report_figures(problem, base_pred, after, held_out, out) -> dict:
    """The PNGs of the report in the folder ``out``: {name: path}. ``after``: the extension's
    prediction or None; ``held_out``: its held-out predictions, each group's from the fit
    without it, or None."""
    if problem.kind == "one_wheel":
        return {k: _one_wheel_figure(problem, k, base_pred, after, held_out, out / f"{k}.png")
                for k in problem.outputs}
    return {"trajectories": _trajectories(problem, base_pred, after, held_out, out / "trajectories.png")}


def _load_levels(d):
    """Each row's load level (rounded to 0.1 × the median load) and the levels to draw as series:
    loads as a designed factor (a few levels, each with a curve of >= 3 rows per slip angle); a
    load measured per row (as in the CMU data) is not split into series (None)."""
    bdeg = np.round(np.degrees(d.beta))
    betas = np.unique(bdeg)
    lev = np.round(d.load / (0.1 * np.median(d.load))) * 0.1 * np.median(d.load)
    designed = len(np.unique(lev)) <= 5 and all(
        np.sum((bdeg == b) & (lev == L)) >= 3 for b in betas for L in np.unique(lev[bdeg == b]))
    return lev, (np.unique(lev) if designed else None)


def _one_wheel_figure(problem, k, base_pred, after, held_out, path) -> str:
    """Output ``k`` against the slip ratio (or the rim speed), one panel per slip angle."""
    plt = pyplot()
    d = problem.data
    bdeg = np.round(np.degrees(d.beta))
    betas = np.unique(bdeg)
    lev, loads = _load_levels(d)
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    fig, axes = plt.subplots(1, len(betas), figsize=(3.0 * len(betas), 3.0), sharey=True, squeeze=False)
    for ax, b in zip(axes[0], betas):
        at_b = bdeg == b
        # at β = 90° eq 10 gives s = 0 (no spin) or 1 (any spin): plot against the rim speed
        by_rim = d.rim_speed is not None and np.ptp(d.rim_speed[at_b]) > 0 and (
            b >= 89.5 or np.ptp(d.slip[at_b]) < 0.05)
        xall = d.rim_speed * 1e3 if by_rim else d.slip
        for j, L in enumerate(loads if loads is not None else [None]):
            m = at_b & (True if L is None else lev == L)
            o = np.argsort(xall[m])
            x = xall[m][o]
            col = colors[j % len(colors)]
            # a level's label: the mean of its rows' loads (the level is rounded to 0.1 × the median)
            lab = "" if L is None else f" {np.mean(d.load[lev == L]):.3g} N"
            ax.errorbar(x, d.outputs[k][m][o], yerr=problem.sigma[k][m][o], fmt="o", ms=3,
                        color=col, label="measured" + lab)
            ax.plot(x, base_pred[k][m][o], "--", color=col, lw=1, label="before" + lab if j == 0 else None)
            if after is not None:
                ax.plot(x, after[k][m][o], "-", color=col, lw=1.2, label="after" + lab if j == 0 else None)
            if held_out is not None and k in held_out:
                ax.plot(x, held_out[k][m][o], ":", color=col, lw=1.2,
                        label="held out" + lab if j == 0 else None)
        ax.set_title(f"β = {b:g}°", fontsize=8)
        ax.set_xlabel("rim speed rω [mm/s]" if by_rim else "slip ratio")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(k)
    axes[0][0].legend(fontsize=5)
    fig.suptitle(f"{k}: measured (points), model before (dashed) and after (solid) the extension"
                 + (f"; dotted: held out (each {problem.groups[0]} group predicted by the fit to the others)"
                    if held_out is not None else ""), fontsize=8)
    return save_png(fig, path)


def _trajectories(problem, base_pred, after, held_out, path) -> str:
    """Every run's measured and simulated trajectory, x against y."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 4))
    for i, (r, p) in enumerate(zip(problem.data.runs, base_pred)):
        ax.plot(r.x, r.y, "k.", ms=2, label="measured" if i == 0 else None)
        if p is not None:
            ax.plot(p["x"], p["y"], "r--", lw=1, label="model before" if i == 0 else None)
        if after is not None and after[i] is not None:
            ax.plot(after[i]["x"], after[i]["y"], "b-", lw=1, label="after" if i == 0 else None)
        if held_out is not None and held_out[i] is not None:
            ax.plot(held_out[i]["x"], held_out[i]["y"], "b:", lw=1,
                    label="held out (fit without the run)" if i == 0 else None)
    ax.set_xlabel("x_h [m]")
    ax.set_ylabel("y_h [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return save_png(fig, path)


def force_split_figure(rows, path) -> str:
    """The force split's rolling rows (:func:`problems.force_split.force_split_of`): the side-wall
    and the shear factor each row needs at its measured sinkage, against the lateral speed share,
    one series per slip angle."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    angles = sorted({round(r["slip_angle_deg"]) for r in rows})
    for k, ang in enumerate(angles):
        g = [r for r in rows if round(r["slip_angle_deg"]) == ang and r["rim_speed_m_s"] > 0]
        for ax, key in zip(axes, ("side_wall_factor", "shear_factor")):
            pts = [(r["lateral_speed_share"], r[key], r[key + "_se"]) for r in g if r[key] is not None]
            if pts:
                q, v, e = zip(*pts)
                ax.errorbar(q, v, yerr=e, marker="o", ms=3, lw=1, capsize=2, color=f"C{k}", label=f"β = {ang}°")
    for ax, what in zip(axes, ("side-wall factor b_f", "shear factor μ_f")):
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set_xlabel("lateral speed share q = |v_y| / √(v_y² + (rω)²)")
        ax.set_ylabel(what)
        ax.grid(alpha=0.3)
    axes[0].set_title("side wall needed at the measured sinkage (rolling rows)", fontsize=9)
    axes[1].set_title("shear needed at the measured sinkage (rolling rows)", fontsize=9)
    axes[1].legend(fontsize=7)
    return save_png(fig, path)


def scorecard_figure(card, path, anchors=None) -> str:
    """The scorecard's per-slip-angle errors as error bars (mean ± population SD over each slip
    angle's conditions), one panel per output, a series per set and per anchor model with rows,
    as the authors draw theirs: Fx and Fy in % of the load, the sinkage in % of r."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(14, 4.2), sharex=True)
    titles = {"baseline": "base set", "in_sample": "fitted set, in sample", "held_out": "fitted set, held out"}
    series = [(titles[s], [r for r in card["rows"] if r["set"] == s]) for s in titles]
    series += [(m["title"], m["rows"]) for m in (anchors or {}).get("models", {}).values() if m["rows"]]
    series = [(label, rows) for label, rows in series if rows]
    width = 10.0 / max(len(series), 1)
    for ax, (key, unit, title) in zip(axes, (("Fx", "pct", "Fx error [% of load]"), ("Fy", "pct", "Fy error [% of load]"),
                                             ("sinkage", "pct_r", "sinkage error [% of r]"))):
        for i, (label, rows) in enumerate(series):
            b = np.array([r["beta_deg"] for r in rows]) + (i - (len(series) - 1) / 2) * width
            mean = np.array([np.nan if r[f"{key}_mean_{unit}"] is None else r[f"{key}_mean_{unit}"] for r in rows])
            sd = np.array([np.nan if r[f"{key}_sd_{unit}"] is None else r[f"{key}_sd_{unit}"] for r in rows])
            ax.errorbar(b, mean, yerr=sd, fmt="o", ms=4, capsize=3, label=label)
        ax.axhline(0.0, color="0.5", lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("slip angle β [°]")
        ax.grid(alpha=0.3)
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 3), fontsize=8, bbox_to_anchor=(0.5, -0.16))
    fig.suptitle(f"{card['wheel']}: model − data, mean ± SD over each slip angle's conditions")
    return save_png(fig, path)
