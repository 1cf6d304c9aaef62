"""A run's summary in words, as ``moonraker run`` prints it: what was run (and on which rover and
ground), how it went, how long it took; and the warnings the summary carries (clipped table
lookups, a suspicious terrain, a fitted set used beyond its data), said apart on stderr."""

from __future__ import annotations


def summary_lines(summary: dict, cfg) -> list[str]:
    """The text report of a run's ``summary`` (``RunResult.summary``) made with config ``cfg``."""
    s = summary
    lines = [(f"traverse: slope {s['slope_deg']:g} deg, heading {s['heading_deg']:g} deg, {s['speed_m_s']:g} m/s "
              f"for {s['duration_s']:g} s ({s['mode']} mode, {cfg.input} input) -> {s['status']}")]
    if (s.get("rover", "moonraker"), s.get("wheels", 4), s.get("terrain", "plane")) != ("moonraker", 4, "plane") \
            or "soils" in s:
        ground = s.get("terrain", "plane") + (f" (horizon slope {s['horizon_slope_deg']:.2f} deg)"
                                              if "horizon_slope_deg" in s else "")
        soils = f"; soils {', '.join(s['soils'])} (a soil map)" if "soils" in s else ""
        lines.append(f"  rover {s.get('rover')} ({s.get('wheels')} wheels) on {ground}{soils}")
    if (s["true_slope_deg"], s["true_heading_deg"], s["wheel_rate_scale"]) != (s["slope_deg"], s["heading_deg"], 1.0):
        lines.append(f"  calibrated: true slope {s['true_slope_deg']:g} deg, true heading {s['true_heading_deg']:g} "
                     f"deg, wheel rates x{s['wheel_rate_scale']:g}")
    if "distance_m" in s:
        lines.append(f"  distance {s['distance_m']:.3f} m, side slip {s['side_slip_m']:.3f} m "
                     f"({100 * s['side_slip_ratio']:.1f} % of distance), drift angle {s['drift_angle_deg']:.2f} deg")
        lines.append(f"  mean slip {s['mean_slip']:.3f}, slip angle {s['mean_slip_angle_deg']:.2f} deg, "
                     f"heading creep {s.get('heading_creep_deg_s', 0.0):.3f} deg/s, energy {s['energy_J']:.2f} J")
    lines.append(f"  wall {s['wall_s']:.2f} s ({s['rtf']:.0f}x real time), "
                 + (f"table {s['table_id']}" if s["table_id"] else "model evaluated every step (no table)"))
    return lines


def summary_warnings(summary: dict) -> list[str]:
    """The warnings of a run's ``summary``: force-table lookups clipped at the table's edges, and
    the ways a fitted set was used beyond the range of its data."""
    out = []
    if summary.get("clipped_lookups"):
        out.append(f"{summary['clipped_lookups']} force-table lookups were outside the table and clipped "
                   "(use --direct, or a table whose range covers this run)")
    return out + list(summary.get("setup_warnings", [])) + list(summary.get("beyond_fitted_domain", []))
