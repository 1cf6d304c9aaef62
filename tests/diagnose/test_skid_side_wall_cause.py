"""The skid side wall as a catalogue cause: a candidate only where the data and the model's
options let it act (Ishigami's side wall; rows at a slip angle between 0 and 90°)."""

import numpy as np

from moonraker_mj.diagnose import CATALOGUE, OneWheelProblem
from moonraker_mj.measured import load_one_wheel
from moonraker_mj.synth import synth_one_wheel
from moonraker_mj.variants import soil_variant

CAUSE = CATALOGUE["skid_side_wall"]


def test_the_skid_side_wall_is_a_candidate_only_where_it_can_move_a_prediction(tmp_path):
    """Straight-ahead rows (β = 0 only), or a model whose side wall is not Ishigami's combination
    (the thesis preset's eq 26): k_w changes no prediction, so the cause is no candidate (a fit of
    a parameter the data cannot see, its standard error infinite); the default plan at 0–30° under
    the default options: a candidate, and k_w moves its predictions."""
    ahead = OneWheelProblem(load_one_wheel(synth_one_wheel(tmp_path / "ahead", effect="none", slip_angles_deg=(0.0,))))
    angled_data = load_one_wheel(synth_one_wheel(tmp_path / "angled", effect="none"))
    angled, thesis = OneWheelProblem(angled_data), OneWheelProblem(angled_data, "thesis")
    moved = {}
    for name, p in (("ahead", ahead), ("angled", angled), ("thesis", thesis)):
        base, on = p.predict(p.soil), p.predict(soil_variant(p.soil, {"skid_side_wall": 2.0}))
        moved[name] = max(float(np.max(np.abs(on[k] - base[k]))) for k in base if isinstance(base[k], np.ndarray))
    assert moved["ahead"] == 0.0 and moved["thesis"] == 0.0 and moved["angled"] > 1e-3, moved
    assert not ahead.applicable(CAUSE) and not thesis.applicable(CAUSE) and angled.applicable(CAUSE)
