"""scripts/bench_diagnose.py: the CMU case's searches are compared on the data they say they are."""

import importlib.util
from pathlib import Path
from types import SimpleNamespace

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "bench_diagnose.py"


def test_the_unscreened_reference_runs_on_the_rows_alone_as_the_screened_case_it_is_set_beside(monkeypatch):
    """The CMU folder carries static tests, fitted by default: the screened case runs on the rows
    alone (the report's pass), the default with them beside it, and ``--reference``'s unscreened
    search on the rows alone too, so that its held-out errors and CPU compare with the screened
    case's (the diagnosis itself replaced by a stub recording what it was asked: no search runs)."""
    spec = importlib.util.spec_from_file_location("bench_diagnose", SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    calls = []
    details = {"Fx_rmse_over_load": 0.04, "Fy_rmse_over_load": 0.05, "force_rmse_over_load": 0.045}
    result = {"rows": 54, "candidates": [], "causes": [], "gain": {"held_out_details_after": details},
              "search": {"passes_made": [], "swaps": [], "pruned": []},
              "static_tests": {"sinkage_rmse_after_m": 7e-4}}

    def fake_diagnose(data, **kw):
        calls.append(kw)
        return result

    monkeypatch.setattr(mod, "diagnose", fake_diagnose)
    monkeypatch.setattr(mod, "load_dataset", lambda d: SimpleNamespace(static=("a test",)))
    out = mod.cmu_case("cmu", True, lambda m: None)
    assert [kw.get("static_tests", "default") for kw in calls] == [False, "default", False]
    assert [kw.get("screen", True) for kw in calls] == [True, True, False]
    assert "with_static_tests" in out and "unscreened" in out
