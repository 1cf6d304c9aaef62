"""The traverse diagnosis's correlated-noise likelihood: the lag-1 estimator, the white-plus-drift model's
Kalman prewhitening against the exact GLS, and a diagnosis (no simulation) that reports it and does
not take a random walk for a cause."""

import json
import math

import numpy as np
import pytest

from moonraker_mj import MoonrakerError
from moonraker_mj.diagnose.noise import (drift_covariance, drift_filter, drift_quadratic_form, drift_whiten, fit_drift,
                                    fit_series, implied_lag1, lag1_autocorrelation, whiten_series)


def test_ar1_estimator_on_white_noise_and_a_random_walk():
    rng = np.random.default_rng(4)
    n = 2000
    white = rng.normal(size=n)
    rho_w = lag1_autocorrelation(white)
    assert rho_w < 0.05
    walk = np.cumsum(rng.normal(size=n))
    rho_rw = lag1_autocorrelation(walk)
    assert 0.98 <= rho_rw <= 0.99  # bounded to 0.99
    assert lag1_autocorrelation(-walk[1:] * (-1) ** np.arange(n - 1)) == 0.0  # anticorrelated: floored at 0


def test_lag1_estimator_on_an_ar1_series():
    rng = np.random.default_rng(5)
    n, rho = 4000, 0.8
    r = np.empty(n)
    r[0] = rng.normal()
    for t in range(1, n):  # unit marginal variance
        r[t] = rho * r[t - 1] + math.sqrt(1 - rho * rho) * rng.normal()
    assert lag1_autocorrelation(r) == pytest.approx(rho, abs=0.03)
    with pytest.raises(MoonrakerError, match="NaN"):
        lag1_autocorrelation(np.array([0.0, np.nan, 1.0]))


def test_kalman_prewhitening_is_the_exact_gls():
    rng = np.random.default_rng(6)
    r = rng.normal(size=60) + np.cumsum(0.3 * rng.normal(size=60))
    for rho, q in ((0.0, 0.0), (0.0, 0.4), (0.7, 0.2), (0.99, 0.09)):
        C = drift_covariance(r.size, rho, q)
        w, logdet = drift_filter(r, rho, q)
        assert w @ w == pytest.approx(r @ np.linalg.solve(C, r), rel=1e-10)
        assert logdet == pytest.approx(np.linalg.slogdet(C)[1], rel=1e-10, abs=1e-12)


def test_the_o_n_forms_match_the_dense_covariance():
    rng = np.random.default_rng(8)
    J = rng.normal(size=(80, 3))
    r = rng.normal(size=80)
    for rho, q in ((0.0, 0.0), (0.0, 0.5), (0.6, 0.3), (0.99, 0.05)):
        C = drift_covariance(80, rho, q)
        assert drift_quadratic_form(J, rho, q) == pytest.approx(J.T @ C @ J, rel=1e-10, abs=1e-12)
        d = np.sqrt(np.diag(C))
        assert implied_lag1(80, rho, q) == pytest.approx(float(np.mean(np.diag(C, 1) / (d[1:] * d[:-1]))), abs=1e-12)
        w, logdet = drift_filter(r, rho, q)
        chi2, logdet2 = drift_filter(r, rho, q, innovations=False)
        assert chi2 == pytest.approx(w @ w, rel=1e-12) and logdet2 == logdet


def test_whitening_is_the_generalised_least_squares_map():
    """drift_whiten is linear and the filter's own innovations: |W r|² = rᵀ C⁻¹ r, (WJ)ᵀ(WJ) = Jᵀ C⁻¹ J,
    so least squares on whitened residuals is the likelihood's maximum for fixed noise parameters."""
    rng = np.random.default_rng(12)
    r, J = rng.normal(size=70), rng.normal(size=(70, 2))
    for rho, q in ((0.0, 0.0), (0.0, 0.4), (0.8, 0.1), (0.99, 0.02)):
        C = drift_covariance(70, rho, q)
        w = drift_whiten(r, rho, q)
        assert w == pytest.approx(drift_filter(r, rho, q)[0], rel=1e-12, abs=1e-12)
        assert w @ w == pytest.approx(r @ np.linalg.solve(C, r), rel=1e-10)
        Jw = drift_whiten(J, rho, q)
        assert Jw.T @ Jw == pytest.approx(J.T @ np.linalg.solve(C, J), rel=1e-10, abs=1e-12)
        assert drift_whiten(r + 2.0 * J[:, 0], rho, q) == pytest.approx(w + 2.0 * Jw[:, 0], abs=1e-12)


def test_series_are_whitened_with_their_own_noise():
    rng = np.random.default_rng(13)
    blocks = [(0, "x", slice(0, 60)), (0, "y", slice(60, 120))]
    r = np.concatenate([rng.normal(size=60), rng.normal(size=60) + np.cumsum(0.4 * rng.normal(size=60))])
    noise = fit_series(r, blocks, 50.0)
    w = whiten_series(r, blocks, noise)
    for (_, _, sl), s in zip(blocks, noise["series"]):
        assert w[sl] == pytest.approx(drift_whiten(r[sl], s["rho"], s["q"]))
    assert w @ w == pytest.approx(noise["chi2"], rel=1e-9)  # the Σ w² the likelihood holds
    with pytest.raises(MoonrakerError, match="whitened with the noise of"):
        whiten_series(r, blocks[::-1], noise)


def test_drift_model_tells_white_noise_from_a_random_walk():
    rng = np.random.default_rng(7)
    n = 150
    white = fit_drift(rng.normal(size=n))
    assert white["m2ll_white"] - white["m2ll"] < 6 and white["lag1"] < 0.1 and white["m2ll"] <= white["m2ll_white"]
    walk = fit_drift(rng.normal(size=n) + np.cumsum(0.3 * rng.normal(size=n)))  # q = 0.09 a sample
    assert walk["rho"] >= 0.9 and 0.02 < walk["q"] < 0.4 and walk["lag1"] > 0.5
    assert walk["m2ll_white"] - walk["m2ll"] > 40  # 77: the drift is the likelier noise


def _dataset(tmp_path, rng, runs=2, n=150, hz=5.0, drift_step=0.3):
    """Two straight runs at 3 cm/s, 3 mm and 0.3° white noise, and in y a random walk of
    ``drift_step`` σ a sample (correlated noise, no effect)."""
    d = tmp_path / "trav"
    d.mkdir()
    lines = ['[rover]\nset = "moonraker"\n[soil]\nset = "toyoura"\n']
    for k in range(1, runs + 1):
        t = np.arange(n) / hz
        x = 0.03 * t + rng.normal(0, 0.003, n)
        y = 0.003 * (rng.normal(size=n) + np.cumsum(np.r_[0.0, drift_step * rng.normal(size=n - 1)]))
        yaw = rng.normal(0, 0.3, n)
        (d / f"r{k}.csv").write_text("time_s,x_m,y_m,yaw_deg\n" + "".join(
            f"{a:.3f},{b:.6f},{c:.6f},{e:.4f}\n" for a, b, c, e in zip(t, x, y, yaw)))
        lines.append(f'[[run]]\nfile = "r{k}.csv"\nslope_deg = 10.0\nheading_deg = 0.0\nspeed_m_s = 0.03\n')
    (d / "manifest.toml").write_text("\n".join(lines))
    return d


def test_a_random_walk_is_not_taken_for_a_cause_and_the_correlation_is_reported(tmp_path, monkeypatch):
    """The simulation replaced by a straight line whose side drift grows with the grouser scale
    (a ramp, (g − 1) × 2 mm/s): as independent samples a ramp fitted to the measured random walk
    is strong evidence (ΔBIC ≥ 10); with the correlated-noise likelihood it is not, and the
    diagnosis reports the drift in y and none in x."""
    from moonraker_mj.diagnose import TraverseProblem, diagnose

    def fake_predict(self, soil, run=None):
        g = soil.values.grouser_scale
        return [{"x": 0.03 * r.t, "y": (g - 1.0) * 0.002 * r.t, "yaw": np.zeros_like(r.t), "status": "ok"}
                for r in self.data.runs]

    monkeypatch.setattr(TraverseProblem, "predict", fake_predict)
    monkeypatch.setattr(TraverseProblem, "prefetch", lambda self, models: None)  # predict simulates nothing
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    res = diagnose(_dataset(tmp_path, np.random.default_rng(8)), write_set=False)
    grouser = next(c for c in res["candidates"] if c["name"] == "grouser_effectiveness")
    assert grouser["delta_bic_independent"] >= 10 > grouser["delta_bic"], grouser
    assert res["cause"] != "grouser_effectiveness" and res["causes"] == []
    assert "AR(1) drift" in res["noise_model"]
    rc = res["residual_correlation"]
    assert rc["of"] == "base model" and rc["runs"] == ["r1.csv", "r2.csv"]
    assert set(rc) >= {"x", "y", "yaw"} and res["baseline_residual_correlation"]["y"] == rc["y"]
    assert all(v > 0.5 for v in rc["y"]["lag1"]) and all(v >= 0.9 for v in rc["y"]["drift_rho"])
    assert all(v < 0.15 for v in rc["x"]["lag1"] + rc["yaw"]["lag1"])
    assert all(0.0 <= v <= 0.99 for ch in ("x", "y", "yaw") for v in rc[ch]["lag1_sample"] + rc[ch]["drift_rho"])


def test_the_cli_prints_the_residual_correlation(tmp_path, monkeypatch, capsys):
    from moonraker_mj.cli import main
    from moonraker_mj.diagnose import TraverseProblem

    monkeypatch.setattr(TraverseProblem, "predict", lambda self, soil, run=None: [
        {"x": 0.03 * r.t, "y": np.zeros_like(r.t), "yaw": np.zeros_like(r.t), "status": "ok"} for r in self.data.runs])
    monkeypatch.setattr(TraverseProblem, "prefetch", lambda self, models: None)  # predict simulates nothing
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    assert main(["diagnose", str(_dataset(tmp_path, np.random.default_rng(9))), "--no-write", "--quiet"]) == 0
    line = next(s for s in capsys.readouterr().out.splitlines() if "residual lag-1 correlation" in s)
    assert line.strip().startswith("residual lag-1 correlation, fitted noise model / residuals (base model; per run): x ")
    y = [[float(x) for x in v.split("/")] for v in line.split("; y ")[1].split(";")[0].split(", ")]
    assert len(y) == 2 and min(min(pair) for pair in y) > 0.5, line  # the model's and the residuals' own


def test_a_traverse_summary_is_what_the_cli_prints(tmp_path, monkeypatch, capsys):
    """diagnose.summary_lines of the JSON result: the lines the CLI prints, the wheel rates and the
    residual correlation of traverses with them (the simulation replaced as above)."""
    from moonraker_mj.cli import main
    from moonraker_mj.diagnose import TraverseProblem, summary_lines

    monkeypatch.setattr(TraverseProblem, "predict", lambda self, soil, run=None: [
        {"x": 0.03 * r.t, "y": np.zeros_like(r.t), "yaw": np.zeros_like(r.t), "status": "ok"} for r in self.data.runs])
    monkeypatch.setattr(TraverseProblem, "prefetch", lambda self, models: None)  # predict simulates nothing
    monkeypatch.setenv("MOONRAKER_MJ_HOME", str(tmp_path / "home"))
    argv = ["diagnose", str(_dataset(tmp_path, np.random.default_rng(9))), "--no-write", "--quiet"]
    assert main([*argv, "--json"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert main(argv) == 0
    printed = capsys.readouterr().out.splitlines()
    assert any(line.startswith("  wheel rates: ") for line in printed)
    assert summary_lines(result) == printed
