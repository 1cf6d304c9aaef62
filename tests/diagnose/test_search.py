"""The forward search over cause sets: a beam of cause sets per size finds the pair that a greedy
search, committed to the best single cause, cannot reach; sets reached twice are kept once."""

import math

import numpy as np
import pytest

from moonraker_mj.diagnose import CATALOGUE, diagnose, fit_causes
from moonraker_mj.diagnose.selection import cross_validate_fit, forward_search, prune, swap_refine
from moonraker_mj.errors import MoonrakerError
from moonraker_mj.parameters import load_soil

from ..conftest import shared_data_or_skip


class LinearProblem:
    """A stand-in problem whose one output is linear in soil parameters: ``directions`` maps a
    soil field to (step, direction), the output moving by ``direction`` per ``step`` of the field
    from the toyoura value; the truth is ``target`` plus a fixed "noise" of σ = 1e-3."""

    kind = "one_wheel"

    def __init__(self, directions, target):
        self.soil = load_soil("toyoura")
        self.data = None
        self.directions = directions
        self.base = {k: getattr(self.soil.values, k) for k in directions}
        x = np.linspace(0.0, 1.0, 60, endpoint=False)
        self.target = target + 1e-3 * np.cos(10 * np.pi * x)
        self.groups = ("fold", np.arange(60) % 4)  # interleaved: each fold sees the whole period

    def predict(self, soil, run=None):
        return {"y": sum((getattr(soil.values, k) - self.base[k]) / step * g
                         for k, (step, g) in self.directions.items())}

    def residuals(self, pred, rows=None):
        r = (pred["y"] - self.target) / 1e-3
        return r if rows is None else r[rows]

    def errors(self, pred, rows=None):
        e = float(np.sqrt(np.mean((pred["y"] - self.target) ** 2)))
        return {"error": e, "model_error": e}


X = np.linspace(0.0, 1.0, 60, endpoint=False)
G1, G2, G3, G4 = (np.sin(2 * np.pi * X), np.cos(2 * np.pi * X), np.sin(4 * np.pi * X), np.sin(6 * np.pi * X))
CAUSES = [CATALOGUE[n] for n in ("cohesion", "friction_angle", "sinkage_exponent")]
# the cheapest search, greedy, without swaps or the backward check: what the tests below compare the
# wider searches and a start set against (the default is the whole procedure, moonraker_mj.diagnose.search)
GREEDY = {"beam": 1, "swap": False, "prune": False}


def _singles(p):
    """The single-cause fits, in BIC order and cross-validated, as ``diagnose`` hands them on."""
    singles = sorted((fit_causes(p, [c], max_nfev=60) for c in CAUSES), key=lambda f: f.bic)
    for f in singles:
        cross_validate_fit(p, f)
    return fit_causes(p, []), singles


def test_a_beam_finds_the_pair_the_greedy_search_cannot_reach():
    """Cohesion moves the output along G1 + G2 + 0.3 G4, the friction angle along G1, the exponent
    along G2; the truth is G1 + G2. Cohesion alone fits best (it has most of both), every set
    holding it keeps part of 0.3 G4, and the greedy search, committed to it, stops there."""
    p = LinearProblem({"c": (1000.0, G1 + G2 + 0.3 * G4), "phi": (0.1, G1), "n": (0.3, G2)}, G1 + G2)
    base, singles = _singles(p)
    assert singles[0].names == ("cohesion",)  # the best single cause is not part of the truth
    greedy, g_path = forward_search(p, CAUSES, singles, base, 2, 1, lambda m: None)
    beam, b_path = forward_search(p, CAUSES, singles, base, 2, 3, lambda m: None)
    assert "cohesion" in greedy.names and "cohesion" not in beam.names
    assert set(beam.names) == {"friction_angle", "sinkage_exponent"}
    assert beam.bic < greedy.bic - 100
    assert beam.values["phi"] == pytest.approx(p.base["phi"] + 0.1, abs=1e-3)
    assert beam.values["n"] == pytest.approx(p.base["n"] + 0.3, abs=3e-3)
    assert len(b_path) == 2 and b_path[-1] is beam and set(b_path[0].names) < set(beam.names)


def test_a_swap_takes_out_the_cause_the_greedy_search_committed_to(monkeypatch):
    """The problem above: the greedy pair holds cohesion; swapping it for the other of the true
    pair lowers BIC by far and the held-out error, so the refinement makes that one swap and then
    finds no other. The rig's load, a cause with residuals of its own, is never swapped in (nor
    out): sets with and without it are not scored on the same residuals."""
    from moonraker_mj.diagnose import selection as D  # the searches call its fit_causes

    p = LinearProblem({"c": (1000.0, G1 + G2 + 0.3 * G4), "phi": (0.1, G1), "n": (0.3, G2)}, G1 + G2)
    base, singles = _singles(p)
    greedy, _ = forward_search(p, CAUSES, singles, base, 2, 1, lambda m: None)
    assert "cohesion" in greedy.names
    tried, real = [], D.fit_causes

    def spy(problem, causes, **kw):
        tried.append({c.name for c in causes})
        return real(problem, causes, **kw)

    monkeypatch.setattr(D, "fit_causes", spy)
    said = []
    final, made = swap_refine(p, CAUSES + [CATALOGUE["rig_load"]], greedy, said.append)
    assert set(final.names) == {"friction_angle", "sinkage_exponent"}
    assert len(made) == 1 and made[0]["out"] == "cohesion" and made[0]["delta_bic"] > 100
    assert made[0]["held_out_error"] == final.cv_error < greedy.cv_error
    assert len(said) == 1 and said[0].startswith("  swap cohesion → ")
    assert tried and not any("rig_load" in t for t in tried)
    # from the true pair no swap passes
    again, none = swap_refine(p, CAUSES, final, said.append)
    assert again is final and none == []
    # nor is it swapped out: a set holding the rig's load keeps it in every set tried
    tried.clear()
    with_rig = real(p, [CATALOGUE["cohesion"], CATALOGUE["rig_load"]])
    rig_final, rig_made = swap_refine(p, CAUSES + [CATALOGUE["rig_load"]], with_rig, said.append)
    assert tried and all("rig_load" in t for t in tried)
    assert "rig_load" in rig_final.names and all(m["out"] != "rig_load" for m in rig_made)


def test_the_backward_check_drops_a_cause_the_later_ones_made_superfluous(monkeypatch):
    """Cohesion moves the output along G1 + G2, the friction angle along G1, the exponent along
    G3; the truth is G1 + G2 + G3. In the set of all three the friction angle adds nothing once
    cohesion is there: the check drops it (BIC lower without it, held out no worse) and keeps the
    other two, each of which, dropped, leaves a far worse set. A single cause, and the rig's load
    (residuals of its own), are never dropped."""
    from moonraker_mj.diagnose import selection as D  # the searches call its fit_causes

    p = LinearProblem({"c": (1000.0, G1 + G2), "phi": (0.1, G1), "n": (0.3, G3)}, G1 + G2 + G3)
    three = fit_causes(p, CAUSES)
    said = []
    final, made = prune(p, three, said.append)
    assert set(final.names) == {"cohesion", "sinkage_exponent"}
    assert [m["out"] for m in made] == ["friction_angle"] and made[0]["delta_bic"] < 0
    assert made[0]["held_out_error"] <= made[0]["held_out_error_before"] + 1e-9
    assert made[0]["held_out_error"] == final.cv_error
    assert len(said) == 1 and said[0].startswith("  drop friction_angle: ")
    assert final.values["c"] == pytest.approx(p.base["c"] + 1000.0, rel=1e-3)
    again, none = prune(p, final, said.append)  # the pair is kept
    assert none == [] and set(again.names) == set(final.names)
    single = fit_causes(p, CAUSES[:1])
    assert prune(p, single, said.append) == (single, [])
    tried, real = [], D.fit_causes

    def spy(problem, causes, **kw):
        tried.append({c.name for c in causes})
        return real(problem, causes, **kw)

    monkeypatch.setattr(D, "fit_causes", spy)
    with_rig = real(p, [CATALOGUE["cohesion"], CATALOGUE["sinkage_exponent"], CATALOGUE["rig_load"]])
    rig_final, rig_made = prune(p, with_rig, said.append)
    assert tried and all("rig_load" in t for t in tried) and "rig_load" in rig_final.names


def test_the_backward_check_is_refused_where_it_does_not_apply(tmp_path):
    from moonraker_mj.synth import synth_traverse

    with pytest.raises(MoonrakerError, match="prune = 'yes': must be true or false"):
        diagnose(tmp_path / "not-there", write_set=False, prune="yes")
    trav = synth_traverse(tmp_path / "t", effect="none", seed=1, runs=((10.0, 0.0, 0.03),), duration=2.0)
    with pytest.raises(MoonrakerError, match=r"backward check \(--prune\) is for one-wheel data"):
        diagnose(trav, write_set=False, prune=True)


def test_two_parents_reaching_the_same_set_keep_the_beam_full():
    """The two best singles share their best pair; the second then gives its next extension, so
    the beam of two keeps two sets of two causes, and each set appears once."""
    p = LinearProblem({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)
    base, singles = _singles(p)
    assert [f.names for f in singles[:2]] == [("friction_angle",), ("sinkage_exponent",)]
    said = []
    final, path = forward_search(p, CAUSES, singles, base, 2, 2, said.append)
    pairs = [frozenset(m.split(":")[0].strip(" +").split(" + ")) for m in said]
    assert len(pairs) == 2 and len(set(pairs)) == 2, said
    assert frozenset(final.names) == {"friction_angle", "sinkage_exponent"}
    # the greedy search (beam 1) on the same problem: the same best pair, one set per size
    said1 = []
    g, _ = forward_search(p, CAUSES, singles, base, 2, 1, said1.append)
    assert len(said1) == 1 and frozenset(g.names) == frozenset(final.names)


def test_a_better_fit_of_a_shared_set_must_still_pass_the_held_out_check(monkeypatch):
    """The second parent's start fits the shared pair to a lower χ² (forced here), but that fit
    does worse held out than either parent: it replaces the first fit of the set, is tested
    against each parent as its own, and neither takes it; both go on to their next extension."""
    import dataclasses

    from moonraker_mj.diagnose import selection as D  # the searches call its fit_causes

    p = LinearProblem({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, G1 + 0.9 * G2 + 0.5 * G3)
    base, singles = _singles(p)
    real = D.fit_from  # where the search fits a neighbour set, from one parent's values

    def rigged(problem, start, parent):
        f = real(problem, start, parent)
        if [c.name for c in f.causes] == ["sinkage_exponent", "friction_angle"]:  # the second parent's start
            return dataclasses.replace(f, chi2=0.99 * f.chi2, bic=f.bic - 0.01 * f.chi2, cv_error=1e9)
        return f

    monkeypatch.setattr(D, "fit_from", rigged)
    said = []
    final, path = forward_search(p, CAUSES, singles, base, 2, 2, said.append)
    pairs = {frozenset(m.split(":")[0].strip(" +").split(" + ")) for m in said}
    assert pairs == {frozenset({"friction_angle", "cohesion"}), frozenset({"sinkage_exponent", "cohesion"})}, said
    assert final.cv_error < 1e8 and all(f.cv_error < 1e8 for f in path)


def test_no_significant_single_gives_no_set():
    p = LinearProblem({"phi": (0.1, G1), "n": (0.3, G2), "c": (1000.0, G3)}, np.zeros_like(X))
    base, singles = _singles(p)
    assert forward_search(p, CAUSES, singles, base, 3, 2, lambda m: None) == (None, [])


def test_beam_is_checked_before_anything_is_read(tmp_path):
    for bad in (0, 9, 2.5, True, "3"):
        with pytest.raises(MoonrakerError, match=r"beam = .*\[1, 8\]"):
            diagnose(tmp_path / "not-there", write_set=False, beam=bad)
    with pytest.raises(MoonrakerError, match=r"swap = 'yes': must be true or false"):
        diagnose(tmp_path / "not-there", write_set=False, swap="yes")
    from moonraker_mj.synth import synth_one_wheel

    res = diagnose(synth_one_wheel(tmp_path / "d", effect="none", seed=3), write_set=False, beam=np.int64(2),
                   swap=True)
    assert res["cause"] == "none" and res["search"]["swaps"] == []


def test_on_the_cmu_data_the_beam_reaches_a_lower_bic_than_the_greedy_path():
    """Up to 75° with two causes, the greedy path commits to the slip sinkage (the best single
    cause) and ends higher than the pair the beam finds."""
    from moonraker_mj.measured import read_cmu_single_wheel

    d = read_cmu_single_wheel(shared_data_or_skip("cmu-3d-terramechanics"))
    d = d.subset(np.degrees(d.beta) <= 76.0)
    g = diagnose(d, max_causes=2, write_set=False, **GREEDY)
    b = diagnose(d, max_causes=2, write_set=False, **{**GREEDY, "beam": 3})
    assert g["causes"][0] == "slip_sinkage" and b["causes"] != g["causes"]
    assert b["selection_path"][-1]["score"] < g["selection_path"][-1]["score"] - 500


def test_a_cause_without_room_on_the_soil_is_not_offered():
    """The rim's friction angle may range over [5°, φ]: on a soil with φ at or below 5° it has no
    room, and fitting it would report a value the data cannot set (± 0)."""
    import math

    from moonraker_mj.diagnose.catalogue import has_range
    from moonraker_mj.variants import soil_variant

    soil = load_soil("toyoura")
    assert has_range(CATALOGUE["rim_friction"], soil)
    assert not has_range(CATALOGUE["rim_friction"], soil_variant(soil, {"phi": math.radians(4.0)}))
    assert has_range(CATALOGUE["cohesion"], soil_variant(soil, {"phi": math.radians(4.0)}))


def test_a_parameter_the_data_cannot_set_has_no_finite_standard_error(tmp_path):
    """Fitted with the friction angle below it, the rim's δ acts as φ and moves nothing: its
    standard error is infinite (null in JSON), not the pseudo-inverse's 0, and it stays out of the
    covariance of the fitted set."""
    import math

    from moonraker_mj.diagnose import OneWheelProblem
    from moonraker_mj.diagnose.extension import soil_covariance
    from moonraker_mj.measured import load_one_wheel
    from moonraker_mj.synth import synth_one_wheel

    p = OneWheelProblem(load_one_wheel(synth_one_wheel(tmp_path / "d", effect="friction_angle", magnitude=30.0,
                                                       seed=2)))
    f = fit_causes(p, [CATALOGUE["friction_angle"], CATALOGUE["rim_friction"]],
                   start={"phi": math.radians(30.0), "delta": math.radians(36.0)})
    assert f.values["phi"] < f.values["delta"]
    assert math.isfinite(f.stderr["phi"]) and f.stderr["phi"] > 0 and f.stderr["delta"] == math.inf
    cov = soil_covariance(f)
    assert cov["names"] == ["phi"] and cov["undetermined"] == ["delta"]
    alone = fit_causes(p, [CATALOGUE["rim_friction"]])  # alone it moves the shear: a finite error
    assert 0 < alone.stderr["delta"] < math.inf


class StairProblem(LinearProblem):
    """A LinearProblem whose output also steps by ``jump`` G3 at every ``tread`` pascals of
    cohesion: a model that is not smooth in c on the scale of the fit's finite differences."""

    def __init__(self, directions, target, tread, jump):
        super().__init__(directions, target)
        self.tread, self.jump = tread, jump

    def predict(self, soil, run=None):
        y = super().predict(soil, run)["y"]
        return {"y": y + self.jump * np.floor(soil.values.c / self.tread) * G3}


def test_a_standard_error_on_a_model_that_is_not_smooth_is_flagged():
    """The fit's step in c is 10⁻⁵ of its 20 kPa range, 0.2 Pa; at c = 1000.3 Pa on 1 Pa treads it
    crosses no tread, ten times it crosses two: the derivatives disagree and c is flagged, φ (smooth)
    is not; without the stairs nothing is."""
    from moonraker_mj.diagnose import Fit, rough_warning, smoothness_check

    causes = (CATALOGUE["cohesion"], CATALOGUE["friction_angle"])
    directions = {"c": (100.0, G1), "phi": (0.01, G2)}
    soil = load_soil("toyoura")
    fit = Fit(causes, {"c": 1000.3, "phi": soil.values.phi + 0.02}, {"c": 1.0, "phi": 1e-3}, 0.0, 60, 2, 0.0, 0.0, [])
    stairs = smoothness_check(StairProblem(directions, G1 + G2, tread=1.0, jump=1e-2), fit)
    assert stairs["rough"] == ["c"] and stairs["disagreement"]["phi"] < 1e-3
    assert stairs["steps"] == [1e-5, 1e-4]
    text = rough_warning(stairs)
    assert "fitted c " in text and "standard errors mean little" in text
    smooth = smoothness_check(LinearProblem(directions, G1 + G2), fit)
    assert smooth["rough"] == [] and max(smooth["disagreement"].values()) < 1e-3
    assert rough_warning(smooth) == "" and rough_warning(None) == ""
    broken = StairProblem(directions, G1 + G2, tread=1.0, jump=0.0)
    broken.predict = lambda soil, run=None: {"y": np.full(60, np.nan if soil.values.c > 1000.31 else 0.0)}
    nan = smoothness_check(broken, fit)  # a non-finite derivative is flagged, not taken as smooth
    assert nan["rough"] == ["c"] and nan["disagreement"]["c"] == math.inf
    assert "a non-finite value" in rough_warning(nan)


def test_a_report_with_an_undetermined_parameter_is_strict_json(tmp_path):
    """At β = 0 alone the slip-angle and side-wall causes move nothing (infinite standard
    errors): the report's diagnosis.json must still be strict JSON, with null for them."""
    import json

    from moonraker_mj.synth import synth_one_wheel

    path = synth_one_wheel(tmp_path / "b0", effect="friction_angle", magnitude=33.0, slip_angles_deg=(0.0,))
    res = diagnose(path, write_set=False, report_dir=tmp_path / "rep")
    text = (tmp_path / "rep" / "diagnosis.json").read_text()
    data = json.loads(text, parse_constant=lambda c: pytest.fail(f"non-JSON constant {c} in diagnosis.json"))
    side = {c["name"]: c for c in data["candidates"]}["side_wall_relief"]
    assert side["stderr"]["side_wall_relief"] is None
    assert res["candidates"][0]["stderr"] == data["candidates"][0]["stderr"]  # the finite ones as they were
    assert data["stderr_check"]["rough"] == [] and set(data["stderr_check"]["disagreement"]) == set(data["fitted"])


def test_the_held_out_predictions_are_each_groups_own_fold_and_are_plotted(tmp_path, monkeypatch):
    """A fit's cross-validation keeps its held-out predictions: each slip angle's rows are the
    prediction of the fit without that slip angle (not the full fit's), and the diagnosis's
    report draws them (dotted, "held out"); a traverse's runs are each taken from the fold that
    held the run out (the traverse report itself is drawn in test_blind's traverse case)."""
    from types import SimpleNamespace

    import matplotlib.axes

    from moonraker_mj.diagnose import OneWheelProblem, apply_causes
    from moonraker_mj.diagnose.selection import assembled_predictions
    from moonraker_mj.measured import load_one_wheel
    from moonraker_mj.synth import synth_one_wheel

    p = OneWheelProblem(load_one_wheel(synth_one_wheel(tmp_path / "d", effect="cohesion", magnitude=800.0, seed=4)))
    f = fit_causes(p, [CATALOGUE["cohesion"]])
    cross_validate_fit(p, f)
    _, g = p.groups
    full = p.predict(*apply_causes(p.soil, [CATALOGUE["cohesion"]], f.values))
    for lev in np.unique(g)[[0, -1]]:
        fold = fit_causes(p, [CATALOGUE["cohesion"]], mask=g != lev, start=f.values, max_nfev=25)
        own = p.predict(*apply_causes(p.soil, [CATALOGUE["cohesion"]], fold.values))
        at = g == lev
        assert np.allclose(f.cv_pred["Fx_N"][at], own["Fx_N"][at], rtol=1e-9)
        assert not np.allclose(f.cv_pred["Fx_N"][at], full["Fx_N"][at], rtol=1e-6, atol=0.0)
    labels = []
    plot = matplotlib.axes.Axes.plot

    def spy(self, *args, label=None, **kw):
        labels.append(label)
        return plot(self, *args, label=label, **kw)

    monkeypatch.setattr(matplotlib.axes.Axes, "plot", spy)
    res = diagnose(p.data, write_set=False, report_dir=tmp_path / "rep")
    assert res["cause"] == "cohesion" and (tmp_path / "rep" / "Fx_N.png").is_file()
    assert any(lab and lab.startswith("held out") for lab in labels)
    trav = SimpleNamespace(kind="traverse", data=SimpleNamespace(runs=[0, 1]), groups=("run", np.array([0, 0, 1, 1, 1])))
    held = [(np.array([True, True, False, False, False]), ["a0", "b0"]),
            (np.array([False, False, True, True, True]), ["a1", "b1"])]
    assert assembled_predictions(held, trav) == ["a0", "b1"]


@pytest.fixture(scope="module")
def two_effects(tmp_path_factory):
    """Synthetic data with two effects hidden: a cohesion of 800 Pa on a soil whose stress peaks
    further back (a0 = 0.2), diagnosed from toyoura."""
    import re
    from importlib.resources import files

    from moonraker_mj.synth import synth_one_wheel

    tmp = tmp_path_factory.mktemp("two_effects")
    (tmp / "home" / "soil").mkdir(parents=True)
    text = (files("moonraker_mj.parameters") / "data" / "soil" / "toyoura.toml").read_text()
    text = re.sub(r'^name = .*$', 'name = "toyoura-a0"', text, flags=re.M)
    text, n = re.subn(r'^a0 = \{ value = [^,]+,', "a0 = { value = 0.2,", text, flags=re.M)
    assert n == 1
    (tmp / "home" / "soil" / "toyoura-a0.toml").write_text(text)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("MOONRAKER_MJ_HOME", str(tmp / "home"))
        path = synth_one_wheel(tmp / "d", effect="cohesion", magnitude=800.0, soil="toyoura-a0", seed=3)
    toml = path.with_suffix(".toml")
    toml.write_text(toml.read_text().replace('set = "toyoura-a0"', 'set = "toyoura"'))  # diagnosed from toyoura
    greedy = diagnose(path, write_set=False, max_causes=2, **GREEDY)
    return path, greedy


def test_the_swap_refinement_end_to_end_on_synthetic_data(two_effects):
    """With two causes at most the greedy search takes a larger wheel radius for the stress peak
    and stays beyond noise (`unexplained`); the swap refinement replaces it by the max-stress
    angle, explains the data to within noise and recovers both effects within 3 standard errors."""
    path, greedy = two_effects
    assert greedy["cause"] == "unexplained" and "wheel_radius" in greedy["causes"], greedy["verdict"]
    res = diagnose(path, write_set=False, max_causes=2, beam=1, swap=True, prune=True, report_dir=path.parent / "rep")
    assert set(res["causes"]) == {"max_stress_angle", "cohesion"} and res["cause"] != "unexplained", res["verdict"]
    assert [(s["out"], s["in"]) for s in res["search"]["swaps"]] == [("wheel_radius", "max_stress_angle")]
    assert res["search"]["prune"] and res["search"]["pruned"] == []  # the backward check keeps the true pair
    md = (path.parent / "rep" / "report.md").read_text()
    assert "swapped `wheel_radius` → `max_stress_angle`" in md and "the backward check kept every cause" in md
    # the swapped set ends the selection path, and the root follows the swap out of wheel_radius
    assert set(res["selection_path"][-1]["name"].split(" + ")) == set(res["causes"])
    assert res["cause"] == "max_stress_angle"
    fitted = res["fitted"]
    for name, truth in (("a0", 0.2), ("a1", 0.15), ("c", 800.0)):
        assert abs(fitted[name]["value"] - truth) <= 3 * fitted[name]["stderr"], (name, fitted[name])
    assert res["gain"]["held_out_error_after"] < greedy["gain"]["held_out_error_after"]


def test_a_diagnosis_started_from_a_previous_one_keeps_its_set_where_bic_is_lower(two_effects, tmp_path):
    """--start-from: the previous diagnosis's set, refitted from its values, replaces the greedy
    search's set where its BIC is lower (here the true pair, which the greedy search cannot
    reach), and is recorded in search.start_from; a worse start set is recorded, not taken."""
    import json

    path, greedy = two_effects
    good = {"causes": ["max_stress_angle", "cohesion"],
            "fitted": {"a0": {"value": 0.25}, "a1": {"value": 0.1}, "c": {"value": 600.0}}}
    f = tmp_path / "previous.json"
    f.write_text(json.dumps(good))
    res = diagnose(path, write_set=False, max_causes=2, start_from=f, **GREEDY)
    sf = res["search"]["start_from"]
    assert sf["taken"] and set(sf["causes"]) == set(res["causes"]) == {"max_stress_angle", "cohesion"}, sf
    assert sf["source"] == str(f)
    assert res["cause"] in ("max_stress_angle", "cohesion") and "within noise" in res["verdict"], res["verdict"]
    assert abs(res["fitted"]["c"]["value"] - 800.0) <= 3 * res["fitted"]["c"]["stderr"]
    assert set(res["selection_path"][-1]["name"].split(" + ")) == set(res["causes"])
    # a start set worse than the search's (the greedy set itself with one cause fewer) is not taken
    res2 = diagnose(path, write_set=False, max_causes=2, start_from={"causes": ["wheel_radius"], "fitted": greedy["fitted"]},
                    **GREEDY)
    assert not res2["search"]["start_from"]["taken"] and res2["causes"] == greedy["causes"]


def test_a_start_set_round_trips_a_diagnosis_json_and_a_tie_is_not_taken(two_effects, tmp_path):
    """The --json output of a diagnosis, as a start set on the same data: the same set refitted
    from its own values ties the search's (BIC equal to rounding) and is not taken, and more
    causes than --max-causes are refused."""
    import json

    from moonraker_mj._io import jsonable

    path, greedy = two_effects
    f = tmp_path / "greedy.json"
    f.write_text(json.dumps(jsonable(greedy)))
    res = diagnose(path, write_set=False, max_causes=2, start_from=f, **GREEDY)
    sf = res["search"]["start_from"]
    assert sf["causes"] == greedy["causes"] and not sf["taken"], sf
    assert [c["name"] for c in res["selection_path"]] == [c["name"] for c in greedy["selection_path"]]
    with pytest.raises(MoonrakerError, match="2 causes, more than --max-causes 1"):
        diagnose(path, write_set=False, max_causes=1, start_from=f)


def test_a_start_set_s_values_are_read_in_the_json_s_display_units(tmp_path):
    """Degrees, millimetres and N/mm in a diagnosis JSON become SI start values."""
    from moonraker_mj.diagnose import OneWheelProblem, start_set
    from moonraker_mj.measured import load_dataset
    from moonraker_mj.synth import synth_one_wheel

    path = synth_one_wheel(tmp_path / "d", effect="none", seed=1, load_noise=0.05)
    p = OneWheelProblem(load_dataset(path))
    doc = {"causes": ["friction_angle", "sinkage_offset", "rig_load"],
           "fitted": {"phi": {"value": 30.0, "unit": "deg"}, "sinkage_offset": {"value": 3.0, "unit": "mm"},
                      "rig_load_N": {"value": 17.0, "unit": "N"}, "rig_stiffness": {"value": 0.3, "unit": "N/mm"}}}
    causes, values = start_set(doc, p)
    assert [c.name for c in causes] == doc["causes"]
    assert values == pytest.approx({"phi": math.radians(30.0), "sinkage_offset": 0.003, "rig_load_N": 17.0,
                                    "rig_stiffness": 300.0})


@pytest.mark.parametrize("doc, pattern", [
    ({"causes": ["cohesion", "cohesion"], "fitted": {"c": 1.0}}, "'cohesion' is given twice"),
    ({"causes": ["cohesion"], "fitted": {"c": 10 ** 400}}, "fitted value of c is 1000.*: a finite number"),
    ({"causes": [], "fitted": {}}, "no causes to start from"),
    ({"causes": ["gravity"], "fitted": {}}, "'gravity' is not in the catalogue"),
    ({"causes": ["rover_weight"], "fitted": {"mass_scale": 1.0}}, "does not apply to these data"),
    ({"causes": ["cohesion"], "fitted": {"c": {"value": None}}}, "fitted value of c is None"),
    ({"causes": ["cohesion"], "fitted": {}}, "fitted value of c"),
    ({"fitted": {}}, "not a diagnosis"),
    ("missing.json", "cannot read it"),
    ("bad.json", "not a diagnosis JSON"),
])
def test_a_start_set_that_cannot_be_used_is_refused_by_name(tmp_path, doc, pattern):
    from moonraker_mj.synth import synth_one_wheel

    path = synth_one_wheel(tmp_path / "d", effect="none", seed=1)
    (tmp_path / "bad.json").write_text("{not json")
    if isinstance(doc, str):
        doc = tmp_path / doc
    with pytest.raises(MoonrakerError, match=pattern):
        diagnose(path, write_set=False, start_from=doc)
    with pytest.raises(MoonrakerError, match="excluded"):
        diagnose(path, write_set=False, start_from={"causes": ["cohesion"], "fitted": {"c": 1.0}},
                 exclude=["cohesion"])


def test_start_from_on_the_command_line(tmp_path, capsys):
    """`moonraker diagnose --start-from`: a missing file is one line and status 2; a start set on
    data without an effect is refitted, reported and not taken."""
    import json

    from moonraker_mj.cli import main
    from moonraker_mj.synth import synth_one_wheel

    path = synth_one_wheel(tmp_path / "d", effect="none", seed=2)
    assert main(["diagnose", str(path), "--no-write", "--quiet", "--start-from", str(tmp_path / "nope.json")]) == 2
    err = capsys.readouterr().err
    assert "--start-from" in err and "cannot read it" in err and "Traceback" not in err
    prev = tmp_path / "prev.json"
    prev.write_text(json.dumps({"causes": ["cohesion"], "fitted": {"c": {"value": 300.0, "unit": "Pa"}}}))
    assert main(["diagnose", str(path), "--no-write", "--quiet", "--start-from", str(prev)]) == 0
    out = capsys.readouterr().out
    assert "start set cohesion:" in out and "not taken" in out and "no discrepancy beyond noise" in out


def test_the_held_out_rule_for_a_step_a_start_set_and_an_extension():
    """A lower held-out force error helps; an equal one helps only with a lower held-out χ² (a
    cause that moves no force), or with strict=False (a start set or a swap: not raising it)."""
    from moonraker_mj.diagnose import Fit
    from moonraker_mj.diagnose.selection import helps_held_out

    def fit(err, chi2):
        return Fit(causes=(), values={}, stderr={}, chi2=0.0, n=1, k=0, bic=0.0, aic=0.0, at_bound=[],
                   cv_error=err, cv_chi2=chi2)

    assert helps_held_out(fit(0.09, 500.0), 0.10, 400.0)
    assert not helps_held_out(fit(0.11, 100.0), 0.10, 400.0)          # a lower χ² does not buy a higher error
    assert helps_held_out(fit(0.10, 300.0), 0.10, 400.0)              # equal force error, lower χ²
    assert not helps_held_out(fit(0.10, 500.0), 0.10, 400.0)
    assert helps_held_out(fit(0.10, 500.0), 0.10, 400.0, strict=False)
    assert not helps_held_out(fit(0.10, 300.0), 0.10, None)           # no reference χ²: the error decides
