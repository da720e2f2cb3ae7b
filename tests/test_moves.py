"""The one move distribution: seeded draws, placement on the stroke, approach labels,
fixed parts, the settle grid, and the envs and suites drawing from it."""

import gymnasium as gym
import numpy as np
import pytest

import presliding_env as pe
from presliding_env.benchmark import SETTLE_MOVES, make_suite, summarize
from presliding_env.moves import MoveDistribution, approach_kind


def test_same_seed_same_moves_and_all_inside_the_stroke():
    dist = MoveDistribution(max_distance_mm=200.0)
    axis = pe.AxisParams()
    a = [dist.sample(np.random.default_rng(3), axis) for _ in range(2)]
    assert np.array_equal(a[0].reference.x_ref_mm, a[1].reference.x_ref_mm)
    rng = np.random.default_rng(0)
    for _ in range(300):
        m = dist.sample(rng, axis)
        x = m.reference.x_ref_mm
        assert x.min() >= axis.stroke_min_mm + dist.margin_mm - 1e-9
        assert x.max() <= axis.stroke_max_mm - dist.margin_mm + 1e-9
        assert dist.min_distance_mm <= abs(m.distance_mm) <= dist.max_distance_mm
        assert dist.min_approach_mm <= abs(m.approach_mm) <= dist.max_approach_mm
        scored = m.reference.moves[m.reference.measured[0]]
        assert scored.distance_mm == pytest.approx(m.distance_mm)
        assert m.approach == approach_kind(m.distance_mm, m.approach_mm)


def test_distances_are_log_uniform_with_both_signs():
    dist = MoveDistribution(min_distance_mm=0.01, max_distance_mm=100.0)
    rng = np.random.default_rng(1)
    d = np.array([dist.sample(rng).distance_mm for _ in range(2000)])
    logs = np.log10(np.abs(d))
    # log-uniform on [-2, 2]: each decade holds about a quarter
    counts = np.histogram(logs, bins=[-2, -1, 0, 1, 2])[0] / d.size
    assert np.all(np.abs(counts - 0.25) < 0.04)
    assert 0.45 < np.mean(d > 0) < 0.55


def test_fixing_parts_keeps_the_generator_in_step():
    dist = MoveDistribution()
    r1, r2 = np.random.default_rng(5), np.random.default_rng(5)
    dist.sample(r1)
    m = dist.sample(r2, approach_mm=-0.5, start_mm=200.0)
    assert m.approach_mm == -0.5 and m.start_mm == 200.0
    assert r1.random() == r2.random()


def test_approach_labels():
    assert approach_kind(1.0, 0.5) == "same" and approach_kind(-1.0, -0.5) == "same"
    assert approach_kind(1.0, -0.5) == "reverse" and approach_kind(-1.0, 0.5) == "reverse"
    assert approach_kind(1.0, 0.0) == "rest"


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"distance_mm": 50.0, "start_mm": 399.0}, "start_mm"),
        ({"distance_mm": float("nan")}, "distance_mm"),
        ({"approach_mm": float("nan")}, "approach_mm"),
        ({"start_mm": float("nan")}, "start_mm"),
        ({"distance_mm": 1e6}, "distance_mm"),
    ],
)
def test_bad_fixed_parts_name_themselves(kwargs, match):
    with pytest.raises(ValueError, match=match):
        MoveDistribution().sample(np.random.default_rng(0), **kwargs)


def test_bad_distribution_fields():
    with pytest.raises(ValueError, match="max_distance_mm"):
        MoveDistribution(min_distance_mm=1.0, max_distance_mm=0.5)
    with pytest.raises(ValueError, match="hold_s"):
        MoveDistribution(hold_s=0.0)


def test_env_draws_its_moves_from_the_distribution():
    env = gym.make("PreslidingAxis-v0", max_distance_mm=20.0, hold_s=0.2)
    env.reset(seed=9)
    inner = env.unwrapped
    assert inner.moves == MoveDistribution(max_distance_mm=20.0, hold_s=0.2)
    # the env's generator after seeding draws exactly the distribution's move
    rng = np.random.default_rng(9)
    inner.randomizer.draw(rng, inner.axis, inner.friction, inner.sensors, None)
    want = inner.moves.sample(rng, inner.axis)
    assert np.array_equal(inner.episode.reference.x_ref_mm, want.reference.x_ref_mm)


def test_settle_suite_is_the_grid_and_records_carry_the_approach():
    suite = make_suite("settle", 0, "reduced")
    assert len(suite) == 6 * 2 * 3
    grid = SETTLE_MOVES.grid(np.random.default_rng(0), np.geomspace(0.01, 200.0, 6))
    for sc, m in zip(suite, grid, strict=True):
        assert np.array_equal(sc.reference.x_ref_mm, m.reference.x_ref_mm)
        assert sc.approach == m.approach and sc.name.endswith("/" + m.approach)
    records = pe.benchmark.evaluate("p-pi", suite[:6])
    assert {r["approach"] for r in records} == {"same", "reverse", "rest"}
    groups = {row["group"] for row in summarize(records, by="approach")}
    assert groups == {"same", "reverse", "rest"}
    assert make_suite("paper")[0].approach == "profile"
