"""The policy search (agents.policy_search, ``python -m agents search``): its cost, a short search
on a small draw, the run folder it writes and how evaluate, ship and export take that folder."""

import json
import math
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("cmaes")
pytest.importorskip("stable_baselines3")

from agents import policy_search as ps  # noqa: E402
from agents.export import ExportError, export  # noqa: E402
from agents.model_io import AgentLoadError, ControllerAgent, load_agent  # noqa: E402
from presliding_env.benchmark import evaluate, summarize  # noqa: E402
from presliding_env.control import PPIAG2DOFIDDD  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _summary(median=0.005, p90=0.01, settled=1.0, moves=10, breaks=0, ov=0.001, ov90=0.002):
    return {"median_settling_time_s": median, "p90_settling_time_s": p90, "fraction_settled": settled,
            "moves": moves, "rule_breaks": breaks, "median_overshoot_mm": ov, "p90_overshoot_mm": ov90}  # fmt: skip


def test_cost_charges_each_part_of_the_bar():
    fffo = {"settle": _summary(ov=0.002, ov90=0.01)}
    best = {"settle": {"median_settling_time_s": 0.005, "p90_settling_time_s": 0.01}}

    def j(**kw):
        return ps.cost({"settle": _summary(**kw)}, fffo, best, draws="wide")

    base = j()
    assert base == pytest.approx(5.0 + 5.0)  # median + p90/2 in ms, nothing else
    assert j(settled=0.8) - base == pytest.approx(100.0 * 2)  # two of ten stops never settle
    assert j(breaks=3) - base == pytest.approx(300.0)
    assert j(p90=0.011) - base == pytest.approx(0.5 + 60.0)  # 1 ms over the best 2-DOF p90
    assert j(ov=0.0035) - base == pytest.approx(5e3 * 0.0005)  # 0.5 µm over the FFFO's + 1 µm
    assert j(median=math.inf) - base == pytest.approx(595.0 + 60.0 * 595.0)  # "never" counts as 600 ms
    assert ps.cost({"settle": _summary(median=0.004)}, fffo, best, "wide", hinge=True) == 0.0  # below the bar


def test_the_margin_charges_the_hard_figures_from_inside_their_limits():
    fffo = {"settle": _summary(ov=0.002, ov90=0.01)}
    best = {"settle": {"median_settling_time_s": 0.005, "p90_settling_time_s": 0.01}}

    def j(margin_mm=0.005, overrun=0.0, before=0.0, **kw):
        r = {**_summary(**kw), "max_overrun_mm": overrun, "max_motion_before_start_mm": before}
        return ps.cost({"settle": r}, fffo, best, "wide", margin_mm=margin_mm)

    base = j()
    assert base == pytest.approx(10.0)  # nothing within 5 µm of a limit: as without the margin
    assert j(overrun=0.005) == pytest.approx(base)  # at the margin's edge
    assert j(overrun=0.0075) - base == pytest.approx(100.0 * 0.25)  # a quarter of the band in
    assert j(before=0.012, breaks=1) - base == pytest.approx(100.0 + 100.0 * 0.7)  # the break and the figure
    assert j(ov90=0.011) - base == pytest.approx(100.0 * 0.5)  # at the P-PI-FFFO's p90 overshoot + 1 µm
    assert j(margin_mm=0.0, overrun=0.009) == pytest.approx(base)  # off: only the break counts
    with pytest.raises(ValueError, match="margin_mm=0.02 must be from 0 to the band"):
        ps.check_recipe(ps.SHIPPED._replace(margin_mm=0.02))


@pytest.mark.parametrize("draws", sorted(ps.DRAWS))
def test_training_and_validation_draws_never_touch_the_benchmark_or_the_held_out_draws(draws):
    """Each recipe seed's training and validation seeds (all four validation sets) are its own (no
    two recipe seeds of 0-4 share one), and none is the benchmark's seed 0 or a held-out draw the
    recipes are chosen or reported on."""
    seen: set[int] = set()
    for k in range(5):
        validation = ps.validation_draws(draws, k, 4)
        own = {sd for d in (ps.training_draws(draws, k), validation) for pairs in d.values() for sd, _ in pairs}
        assert not own & seen and not own & {0, 1020, 1021, 1022, 1023}
        seen |= own
        train = ps.training_draws(draws, k)
        for s, pairs in validation.items():  # each set is the training draws moved by a multiple of the offset
            assert pairs == [(sd + m * ps.VALIDATION_OFFSET, size) for m in (1, 2, 3, 4) for sd, size in train[s]]
        assert ps.validation_draws(draws, k) == ps.training_draws(draws, k, ps.VALIDATION_OFFSET)
    if draws == "wider":  # one more `duty` and `robust` seed than the shipped draws
        wider, wide = ps.training_draws("wider", 0), ps.training_draws("wide", 0)
        assert [len(wider[s]) - len(wide[s]) for s in ps.SUITES] == [0, 1, 1, 0]


def test_encode_decode_round_trip_and_the_ranges():
    space = ps.SPACE + [ps.PREVIEW_BRAKE, ps.DEADBAND, ps.GUARD, ps.VELOCITY_FF]
    z = [(-1.0) ** i * 0.4 * i for i in range(len(space))]
    assert ps.encode(ps.decode(z, space), space) == pytest.approx(z, abs=1e-9)
    start = {name: ps.START[name] for name, *_ in space}  # a start at a range's end is pulled just inside
    assert ps.decode(ps.encode(start, space), space) == pytest.approx(start, rel=0.02)
    for z_far in (-40.0, 40.0):  # saturated: at the range's ends (to the last bit of the power)
        far = ps.decode([z_far] * len(space), space)
        assert all(lo * (1 - 1e-12) <= far[name] <= hi * (1 + 1e-12) for name, lo, hi, _ in space)


def test_the_start_point_is_the_two_baselines_combined():
    space = ps.SPACE + [ps.PREVIEW_BRAKE, ps.DEADBAND]
    c = ps.controller({name: ps.START[name] for name, *_ in space}, brake_plan=True)
    assert isinstance(c, PPIAG2DOFIDDD) and c.identify_inertia and c.trajectory_brake_plan
    assert c.trajectory_preview_periods == 40 and c.delay_safe_fffo_deadband_mm == 0.006
    assert c.trajectory_preview_accel_mm_s2 < c.trajectory_accel_mm_s2  # the gentle braking share 0.3 of 0.6
    plain = ps.controller({name: ps.START[name] for name, *_ in ps.SPACE[:-1]})  # no identification, no deadband
    assert not plain.identify_inertia and plain.delay_safe_fffo_deadband_mm == 0.0
    assert c.brake_guard_share == 0.0  # the guard off unless searched
    guarded = ps.controller({name: ps.START[name] for name, *_ in space + [ps.GUARD]}, brake_plan=True)
    assert guarded.brake_guard_share == 0.7 and guarded.brake_guard_margin_mm == 0.005
    assert c.delay_safe_velocity_ff == 0.0  # the delay-safe loop's velocity feed-forward off unless searched
    fed = ps.controller({name: ps.START[name] for name, *_ in space + [ps.VELOCITY_FF]}, brake_plan=True)
    assert fed.delay_safe_velocity_ff == 0.15


def test_bad_recipes_are_refused():
    with pytest.raises(ValueError, match="draws='nope'"):
        ps.check_recipe(ps.SHIPPED._replace(draws="nope"))
    with pytest.raises(ValueError, match="needs preview_brake"):
        ps.check_recipe(ps.SHIPPED._replace(preview_brake=False))
    with pytest.raises(ValueError, match="guard acts once the look-ahead point has stopped.*needs brake_plan"):
        ps.check_recipe(ps.SHIPPED._replace(guard=True, brake_plan=False))
    with pytest.raises(ValueError, match="generations=0"):
        ps.check_recipe(ps.SHIPPED._replace(generations=0))
    with pytest.raises(ValueError, match="population=3 must be a whole number from 4"):
        ps.check_recipe(ps.SHIPPED._replace(population=3))
    for sets in (0, 5, True, 2.0):
        with pytest.raises(ValueError, match=f"validation_sets={sets!r} must be a whole number from 1 to 4"):
            ps.check_recipe(ps.SHIPPED._replace(validation_sets=sets))
    with pytest.raises(ValueError, match="start='nope' is unknown; choose one of 'la', 'zoh'"):
        ps.check_recipe(ps.SHIPPED._replace(start="nope"))
    with pytest.raises(ValueError, match="workers=0 must be a whole number from 1"):
        ps.Evaluator(0)


def test_every_start_is_a_point_of_the_whole_space():
    """Each named start holds every parameter any recipe searches, inside its range; the
    sampled-exact one differs from the look-ahead one in the trajectory's share and landing only."""
    space = ps.SPACE + [ps.PREVIEW_BRAKE, ps.DEADBAND, ps.GUARD, ps.VELOCITY_FF]
    for start in ps.STARTS.values():
        for name, low, high, _ in space:
            assert low <= start[name] <= high, name
    differ = {k for k in ps.START if ps.START_ZOH[k] != ps.START[k]}
    assert differ == {"share", "landing_offset_mm", "landing_tau_s"}


@pytest.fixture(scope="module")
def searched(tmp_path_factory):
    """One generation of four candidates on the `paper` profile of one training seed, the best
    of them re-scored on its validation draw: the whole pipeline at a small size."""
    tiny = ps.Draws(1000, 1, {"paper": [(0, "reduced")]}, 100.0, 100.0)
    mp = pytest.MonkeyPatch()
    mp.setitem(ps.DRAWS, "tiny", tiny)
    mp.setattr(ps, "TWO_DOF", ("p-pi-ag-2dof-la",))  # one baseline for the bar, not six
    recipe = ps.SHIPPED._replace(draws="tiny", generations=1, population=4, validate=1)
    try:
        result = ps.search(3, recipe)
        again = ps.search(3, recipe, workers=2)  # the same search in a pool of two processes
    finally:
        mp.undo()
    out = tmp_path_factory.mktemp("search") / "search-seed3"
    ps.write_run(out, result)
    return result, again, out


def test_search_is_deterministic_and_records_what_it_found(searched):
    """The same recipe seed gives the same search, in this process or in a pool of workers."""
    result, again, out = searched
    assert {k: v for k, v in result.items() if k != "wall_s"} == {k: v for k, v in again.items() if k != "wall_s"}
    assert result["training_seeds"] == [1003] and len(result["validation"]) == 1
    assert result["controller"]["controller"] == "p-pi-ag-2dof-id-dd"
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["kind"] == "controller" and cfg["algo"] == "cma-es" and cfg["parameters"] == result["parameters"]
    assert "command" in cfg and cfg["versions"]["cmaes"] and cfg["versions"]["cpu"]  # what its CMA-ES rounds with


def test_a_search_run_loads_and_benchmarks_like_an_agent(searched):
    _, _, out = searched
    agent = load_agent(out)
    assert isinstance(agent, ControllerAgent) and agent.name == "search-seed3"
    assert agent.numerics == "float64-exact"
    moves = evaluate(agent, "paper", size="reduced")
    assert {r["controller"] for r in moves} == {"search-seed3"}
    direct = evaluate(agent.controller, "paper", size="reduced")
    assert [r["settling_time_s"] for r in moves] == [r["settling_time_s"] for r in direct]
    assert summarize(moves)[0]["fraction_settled"] == 1.0
    with pytest.raises(AgentLoadError, match="searched controller, not a model trained on"):
        load_agent(out, env_id="PreslidingAxis-v0")
    with pytest.raises(ExportError, match="searched controller, not a network"):
        export(out, out / "x.npz")


def test_a_broken_controller_config_is_refused(tmp_path):
    (tmp_path / "config.json").write_text(json.dumps({"kind": "controller", "controller": {"controller": "nope"}}))
    with pytest.raises(AgentLoadError, match="not a valid controller"):
        load_agent(tmp_path)
    (tmp_path / "config.json").write_text("[1, 2]")
    with pytest.raises(AgentLoadError, match="JSON object"):
        load_agent(tmp_path)


def test_ship_of_a_search_run_writes_the_search_command(searched, tmp_path, monkeypatch):
    import shlex

    from agents import zoo
    from agents.__main__ import build_parser

    _, _, out = searched
    calls = []
    monkeypatch.setattr(zoo, "write_evaluation", lambda dest, name, seeds: calls.append((dest, name, seeds)))
    with pytest.raises(ValueError, match="other settings than `agents search` runs \\(draws, validate\\)"):
        zoo.ship(out, "searched", zoo=tmp_path)  # the tiny draws: no command reproduces them
    cfg = json.loads((out / "config.json").read_text())
    shipped_like = tmp_path / "run" / "search-seed3"
    shipped_like.mkdir(parents=True)
    recorded_before = {k: v for k, v in cfg.items() if k not in ("validation_sets", "schedule")}
    (shipped_like / "config.json").write_text(json.dumps({**recorded_before, "draws": "wide", "validate": 10}))
    with pytest.raises(ValueError, match=r"other settings than `agents search` runs \(schedule\)"):
        zoo.ship(shipped_like, "searched", zoo=tmp_path / "zoo")  # recorded before the schedule: it ran without
    # a run recorded before validation_sets ran with one set, the shipped recipe's: it ships
    (shipped_like / "config.json").write_text(json.dumps({**recorded_before, "schedule": True, "draws": "wide",
                                                          "validate": 10}))  # fmt: skip
    dest = zoo.ship(shipped_like, "searched", zoo=tmp_path / "zoo")
    assert calls == [(dest, "searched", (0,))]
    assert not (dest / "model.zip").exists() and json.loads((dest / "config.json").read_text())["name"] == "searched"
    line = (dest / "train_command.txt").read_text().splitlines()[0]
    args = build_parser().parse_args(shlex.split(line)[3:])
    assert (args.command, args.seeds, args.generations, args.population) == ("search", [3], 1, 4)
    assert args.out == Path("runs/searched")


def test_the_search_command_keeps_a_finished_seed_and_prints_the_seed_table(searched, tmp_path, capsys):
    """``agents search`` run again after an interrupt: the seed whose folder holds a finished
    search is not searched again, and the per-seed table with the IQM covers it."""
    import shutil

    from agents.__main__ import main

    _, _, out = searched
    shutil.copytree(out, tmp_path / "search-seed3")
    code = main(["search", "--seeds", "3", "--out", str(tmp_path), "--table-suites", "paper", "--size", "reduced"])
    printed = capsys.readouterr().out
    assert code == 0 and "holds its finished search" in printed and "generation" not in printed
    assert "| search-seed3 | paper |" in printed and "IQM of 1" in printed


def test_without_cmaes_the_search_says_which_extra_before_it_runs_anything(monkeypatch, capsys):
    import sys

    from agents.__main__ import main

    monkeypatch.setitem(sys.modules, "cmaes", None)  # as on an install without the limit extra
    with pytest.raises(ImportError, match=r"needs cmaes: pip install -e '\.\[limit\]'"):
        ps.search(0)
    assert main(["search", "--seeds", "0", "--out", "unused"]) == 3
    assert "pip install -e '.[limit]'" in capsys.readouterr().err


# -- the portable search: the same candidates on any CPU -------------------------------------
def _degenerate_cma(cls):
    """A CMA whose covariance has a repeated eigenvalue (3 of 15 do after the first generation):
    C = diag(4, 1, 1, 1)."""
    opt = cls(mean=np.zeros(4), sigma=1.0, seed=3, population_size=8)
    opt._C = np.diag([4.0, 1.0, 1.0, 1.0])
    opt._B, opt._D = None, None
    return opt


def _draws(opt, rotate=False):
    B, D = opt._eigen_decomposition()
    if rotate:  # another orthonormal eigenbasis of the same C, as another BLAS kernel may return
        block = np.flatnonzero(np.isclose(D, 1.0))  # the eigenvalue 1, three times
        c, s = math.cos(0.7), math.sin(0.7)
        q = np.eye(4)
        q[np.ix_(block[:2], block[:2])] = [[c, -s], [s, c]]  # two of its axes turned into each other
        q[block[2], block[2]] = -1.0  # and one eigenvector's sign flipped
        opt._B = B @ q
    return np.array([opt._sample_solution() for _ in range(5)])


def test_portable_sampling_does_not_depend_on_which_eigenvectors_eigh_returns():
    """Within a repeated eigenvalue any rotation is an eigenbasis: the library's m + σBDz moves by
    O(1) with it, the symmetric square root's m + σBDBᵀz (the same distribution) does not."""
    library = ps._cma_class()
    assert np.abs(_draws(_degenerate_cma(library), rotate=True) - _draws(_degenerate_cma(library))).max() > 0.1
    portable = ps._portable_cma_class()
    assert np.abs(_draws(_degenerate_cma(portable), rotate=True) - _draws(_degenerate_cma(portable))).max() < 1e-12
    opt = _degenerate_cma(portable)
    draws = np.array([opt._sample_solution() for _ in range(20000)])
    assert np.cov(draws.T) == pytest.approx(np.diag([4.0, 1.0, 1.0, 1.0]), abs=0.1)  # still N(m, σ²C)


def test_snap_rounds_to_the_grid_and_keeps_parameters_to_30_bits():
    z = np.array([0.1234567891234, -3.0, 1e-17])
    assert ps.snap(z) == pytest.approx(z, abs=ps.Z_GRID)
    assert np.all(ps.snap(z + 1e-15) == ps.snap(z))  # last-bit noise lands on the same point
    d = {"kp": 0.008200836031270472, "approach_c": 632.875712266054}
    snapped = ps.snap_parameters(d)
    assert snapped == pytest.approx(d, rel=2.0**-29) and snapped != d
    assert ps.snap_parameters(snapped) == snapped


_KERNEL_PROBE = """
import sys, numpy as np
from agents import policy_search as ps
space = ps.SPACE + [ps.PREVIEW_BRAKE, ps.DEADBAND]
archive = []
def objective(d):  # quantised like a settling time, so close candidates tie as they do in the search
    z = ps.encode(d, space)
    return float(np.round(np.sum((z - 0.3) ** 2) * 4) / 4), {}
ps.cma_minimise({n: ps.START[n] for n, *_ in space}, space, objective, 8, 4, 12, 0.5, archive=archive,
                portable=sys.argv[1] == "portable")
print(repr([[p[n] for n, *_ in space] for _, p, _ in archive]))
"""


@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="OpenBLAS's x86 kernels")
def test_the_portable_search_is_the_same_with_every_openblas_kernel():
    """OpenBLAS picks its kernels by CPU (OPENBLAS_CORETYPE forces one): the library's sampling
    takes another path with another kernel from the second generation on (measured: Prescott and
    SkylakeX differ from this machine's by O(1)); the portable search is the same to the bit."""
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    kernels = ("", "Prescott") + (("Sandybridge",) if " avx " in flags else ())  # Sandybridge's needs AVX
    runs = {}
    for kernel in kernels:
        env = {**os.environ, "OPENBLAS_CORETYPE": kernel} if kernel else os.environ
        out = subprocess.run([sys.executable, "-c", _KERNEL_PROBE, "portable"], env=env, capture_output=True,
                             text=True, check=True, timeout=300)  # fmt: skip
        runs[kernel] = out.stdout
    assert len(runs[""]) > 1000 and all(runs[k] == runs[""] for k in kernels)


def test_the_shipped_search_schedules_its_delay_safe_gains_and_that_cuts_the_overshoot_on_heavier_plants():
    """The shipped recipe runs the delay-safe loop's inertia schedule (``Recipe.schedule``), and
    ``search-la-dd`` has it on.  On the delayed `robust` plants with 1.2× the inertia of the
    reduced suites of training seeds 1100-1102 it is what keeps that controller's overshoot down
    (measured: p90 170.5 → 45.7 µm, median 43.6 → 6.5 µm, every stop settled either way, median
    45.5 → 34.2 ms)."""
    from presliding_env.benchmark import make_suite
    from presliding_env.params import AxisParams

    assert ps.SHIPPED.schedule
    shipped = json.loads((ROOT / "agents" / "zoo" / "search-la-dd" / "config.json").read_text())["controller"]
    assert shipped["delay_safe_inertia_schedule"] is True
    j0 = AxisParams().total_inertia
    heavy = [
        sc
        for seed in (1100, 1101, 1102)
        for sc in make_suite("robust", seed, "reduced")
        if sc.sensors.delay_steps == 1 and sc.axis.total_inertia > 1.1 * j0
    ]
    assert len(heavy) >= 6
    on, off = (
        summarize(evaluate({**shipped, "delay_safe_inertia_schedule": s}, heavy, seeds=[0]))[0] for s in (True, False)
    )
    assert on["fraction_settled"] == off["fraction_settled"] == 1.0
    assert on["p90_overshoot_mm"] <= 0.5 * off["p90_overshoot_mm"]
    assert on["median_overshoot_mm"] <= 0.5 * off["median_overshoot_mm"]
    assert on["median_settling_time_s"] <= off["median_settling_time_s"]
