"""Reference profiles: ramps at the set speed, holds, the scored moves' windows."""

import numpy as np
import pytest

import presliding_env as pe
from presliding_env.references import ProfileBuilder


def test_settling_move_ramp_speed_and_windows():
    ref = pe.settling_move(10.0, start_mm=100.0, speed_mm_s=500.0, hold_s=0.2)
    v = ref.velocity_mm_s()
    assert v.max() == pytest.approx(500.0)
    assert ref.x_ref_mm[0] == 100.0 and ref.x_ref_mm[-1] == 110.0
    (m,) = [ref.moves[i] for i in ref.measured]
    assert m.distance_mm == 10.0
    # the ramp's last sample reaches the target; from end_step on the reference velocity is 0
    assert ref.x_ref_mm[m.end_step - 1] == 110.0 and ref.x_ref_mm[m.end_step - 2] < 110.0
    assert v[m.end_step - 1] > 0.0 and np.all(v[m.end_step :] == 0.0)
    assert (m.hold_end_step - m.end_step) * ref.dt == pytest.approx(0.2, abs=ref.dt)
    assert m.end_step - m.start_step == int(np.ceil(10.0 / (500.0 * ref.dt)))


def test_approach_sets_the_history_and_is_not_scored():
    ref = pe.settling_move(-2.0, start_mm=100.0, approach_mm=1.0, settle_before_s=0.1, hold_s=0.1)
    assert ref.x_ref_mm[0] == 99.0
    assert len(ref.moves) == 2 and ref.measured == (1,)
    approach, scored = ref.moves
    assert approach.target_mm == 100.0 and scored.start_mm == 100.0 and scored.target_mm == 98.0
    assert (scored.start_step - approach.end_step) * ref.dt == pytest.approx(0.1, abs=ref.dt)


def test_paper_profile_targets_and_dwell():
    ref = pe.paper_profile(dwell_s=0.5)
    targets = [m.target_mm for m in ref.moves]
    assert targets == [250.0, 75.0, 325.0, 150.0, 25.0]
    assert ref.measured == tuple(range(5))
    for m in ref.moves:
        assert (m.hold_end_step - m.end_step) * ref.dt == pytest.approx(0.5, abs=ref.dt)
    assert np.abs(ref.velocity_mm_s()).max() == pytest.approx(500.0)


def test_builder_rejects_bad_values():
    with pytest.raises(ValueError, match="dt"):
        ProfileBuilder(0.0, dt=0.0)
    with pytest.raises(ValueError, match="speed_mm_s"):
        ProfileBuilder(0.0).move_to(1.0, speed_mm_s=-1.0)
    with pytest.raises(ValueError, match="duration_s"):
        ProfileBuilder(0.0).hold(-1.0)
    with pytest.raises(ValueError, match="hold_s"):
        pe.settling_move(1.0, hold_s=0.0)
