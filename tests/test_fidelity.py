"""Fidelity: accuracy on long moves and backlash rattle, second-order friction updates, 2SEP
return-point memory (Masing/Madelung) and friction varying along the stroke."""

from __future__ import annotations

import math

import numpy as np
import pytest

import presliding_env as pe
from presliding_env import layout as L
from presliding_env.friction import hysteresis, twosep
from presliding_env.loop import closed_loop_step
from presliding_env.plant import plant_advance
from presliding_env.references import ProfileBuilder
from presliding_env.simulate import prepare

UNQUANTIZED = pe.SensorParams(quantize=False)  # a count flip would dominate a sub-µm check


def rattle_profile() -> pe.Reference:
    """Six slow 25 µm back-and-forth moves: the motor crosses the 20 µm gap every time."""
    b = ProfileBuilder(200.0).hold(0.005)
    for _ in range(6):
        b.move_to(200.025, 25.0).hold(0.01).move_to(200.0, 25.0).hold(0.01)
    return b.hold(0.1).build()


VALIDATION = {
    "3mm": lambda: pe.settling_move(3.0, hold_s=0.3),
    "-33mm": lambda: pe.settling_move(-33.0, hold_s=0.3),
    "120mm": lambda: pe.settling_move(120.0, hold_s=0.3),
    "rattle": rattle_profile,
}
# measured at the defaults (16 sub-steps, contact_refine 8, a contact that cannot pull):
# ≤ 0.020 µm for every friction model, 0.038 µm for the frictionless table, which grazes the
# gap edges (0.06–0.8 µm without the impact refinement)
BOUND_UM = {"none": 0.1}


@pytest.mark.parametrize("case", list(VALIDATION))
@pytest.mark.parametrize("model", pe.FRICTION_MODELS)
def test_default_integrator_matches_a_512_substep_solution(model, case):
    ref = VALIDATION[case]()
    fine = pe.simulate(ref, "p-pi", axis=pe.AxisParams(substeps=512), friction=model, sensors=UNQUANTIZED)
    coarse = pe.simulate(ref, "p-pi", friction=model, sensors=UNQUANTIZED)
    err = max(np.abs(coarse.x_motor_mm - fine.x_motor_mm).max(), np.abs(coarse.x_table_mm - fine.x_table_mm).max())
    assert err * 1e3 < BOUND_UM.get(model, 0.05)


def test_the_512_substep_solution_is_converged():
    """The fine solution used as the truth above: 256 and 512 sub-steps agree to 0.01 µm."""
    ref = VALIDATION["-33mm"]()
    a, b = (
        pe.simulate(ref, "p-pi", axis=pe.AxisParams(substeps=n), sensors=UNQUANTIZED).x_table_mm for n in (256, 512)
    )
    assert np.abs(a - b).max() < 1e-5


def test_impact_refinement_is_what_closes_the_gap():
    """Without it (contact_refine=1) the 120 mm move is 0.17 µm off (0.007 µm with it)."""
    ref = VALIDATION["120mm"]()
    fine = pe.simulate(ref, "p-pi", axis=pe.AxisParams(substeps=512), sensors=UNQUANTIZED).x_table_mm
    plain = pe.simulate(ref, "p-pi", axis=pe.AxisParams(contact_refine=1), sensors=UNQUANTIZED).x_table_mm
    refined = pe.simulate(ref, "p-pi", sensors=UNQUANTIZED).x_table_mm
    assert np.abs(plain - fine).max() > 0.1e-3 > 10 * np.abs(refined - fine).max()


# ---- approach histories ------------------------------------------------------------------


def approach_history(reversal_mm: float, dwell_s: float, distance_mm: float) -> pe.Reference:
    """A reversal of ``reversal_mm`` and back, ``dwell_s`` at rest, then the scored move."""
    b = ProfileBuilder(250.0).hold(0.005).move_to(250.0 + reversal_mm).hold(dwell_s).move_to(250.0)
    return b.hold(0.05).move_to(250.0 - distance_mm).hold(0.15).build()


# reversal [mm], dwell [s], move [mm]: the worst cases of the 72-history scan of
# docs/physics.md for each model, and the corners of the scanned ranges
HISTORIES = [
    (0.005, 0.2, 3.0), (0.05, 0.05, 3.0), (0.5, 0.0, 1.0), (5.0, 0.0, 3.0), (5.0, 0.05, 20.0),
    (5.0, 0.2, 0.01), (0.5, 0.05, 1.0), (0.5, 0.2, 3.0), (0.05, 0.0, 0.1), (0.005, 0.0, 200.0),
    (5.0, 0.2, 200.0), (0.5, 0.05, 20.0),
]  # fmt: skip


@pytest.mark.parametrize("model", pe.FRICTION_MODELS)
def test_default_accuracy_over_approach_histories(model):
    """Reversals of 5 µm–5 mm, dwells 0–200 ms, then 0.01–200 mm moves, against 128 sub-steps
    (within 0.0013 µm of 256 here): within 0.1 µm (measured ≤ 0.084 µm against 256 over the 72
    histories of docs/physics.md, all models)."""
    worst = 0.0
    for r, w, d in HISTORIES:
        ref = approach_history(r, w, d)
        fine = pe.simulate(ref, "p-pi", axis=pe.AxisParams(substeps=128), friction=model, sensors=UNQUANTIZED)
        coarse = pe.simulate(ref, "p-pi", friction=model, sensors=UNQUANTIZED)
        err = max(np.abs(coarse.x_motor_mm - fine.x_motor_mm).max(), np.abs(coarse.x_table_mm - fine.x_table_mm).max())
        worst = max(worst, err)
    assert worst < 0.1e-3


def test_the_nut_mode_rings_at_its_exact_frequency():
    """Undamped masses on a preloaded nut, released from a 1 µm deflection: the stretched
    midpoint step (plant.nut_mode_stretch) keeps the 809 Hz mode's phase exact over 100 ms
    (81 cycles); the plain midpoint rule would lag it by (ω·h)²/12 per radian, 1.1 rad here."""
    axis = pe.AxisParams(
        backlash_mm=0.0, screw_damping=0.0, table_viscous=0.0, motor_viscous=0.0, bearing_friction_nm=0.0
    )
    s, p = prepare(pe.settling_move(1.0, hold_s=0.1), "none", axis, "none", UNQUANTIZED)
    mm, mt, k = axis.motor_inertia, axis.table_inertia, axis.screw_stiffness_nm_mm
    omega = math.sqrt(k * (mm + mt) / (mm * mt))
    centre = (mm * s[L.X_M] + mt * s[L.X_T]) / (mm + mt)
    s[L.X_M], s[L.X_T] = centre + 1e-3 * mt / (mm + mt), centre - 1e-3 * mm / (mm + mt)
    delta = []
    for _ in range(200):
        plant_advance(s, p, 0.0)
        delta.append(s[L.X_M] - s[L.X_T])
    t = axis.control_period_s * np.arange(1, 201)
    assert np.abs(np.array(delta) - 1e-3 * np.cos(omega * t)).max() < 1e-9  # mm: 1 nm of a 1 µm ring
    assert (mm * s[L.X_M] + mt * s[L.X_T]) / (mm + mt) == pytest.approx(centre, abs=1e-9)


# ---- the nut contact cannot pull ---------------------------------------------------------


def _contact_states(ref, **axis):
    s, p = prepare(ref, "p-pi", pe.AxisParams(**axis), "2sep", UNQUANTIZED)
    rows = []
    for k in range(ref.n_steps):
        closed_loop_step(s, p, ref.x_ref_mm[k], 0.0, 0.0)
        rows.append((s[L.X_M] - s[L.X_T], s[L.V_M] - s[L.V_T], s[L.COUPLING_NM]))
    return np.array(rows), p


def test_the_nut_contact_pushes_and_never_pulls():
    """In an overlap the force is the Kelvin–Voigt k·overlap + c·δ̇ clipped at zero: it
    always pushes the masses apart.  The clip is active on this move (the unclipped force
    would pull in some periods), so the check is not vacuous."""
    rows, p = _contact_states(VALIDATION["-33mm"]())
    delta, w, force = rows.T
    half, k, c = 0.5 * p[L.BACKLASH], p[L.K_SCREW], p[L.C_SCREW]
    side = np.sign(delta) * (np.abs(delta) > half)
    assert np.all(side * force >= 0.0)
    assert np.all(force[side == 0] == 0.0)
    kelvin_voigt = k * (delta - side * half) + c * w
    pulling = (side != 0) & (side * kelvin_voigt < 0)
    assert pulling.any() and np.all(force[pulling] == 0.0)


def test_without_backlash_the_nut_is_preloaded_and_bilateral():
    from presliding_env.plant import nut_force

    assert nut_force(1e-4, -1.0, 200.0, 4e-3, 0.0) == pytest.approx(200.0 * 1e-4 - 4e-3)  # pulls
    assert nut_force(0.0101, -10.0, 200.0, 4e-3, 0.01) == 0.0  # with a gap it lets go


SHORT_MAP = pe.FrictionMap(amplitudes=(0.2, 0.1, 0.05), wavelengths_mm=(5.0, 2.0, 1.0))

# Each model's measured order on the rigid axis (docs/physics.md): errors at 4/8/16/32
# sub-steps against 1024.  "2": halving h divides the error by ≥ 3 from 4 to 16 sub-steps;
# "1": by about 2 from 8 on (GMS: a stick→slip switch is taken at the step's mean velocity);
# Coulomb: no clean order at these steps (its tanh regularization time, ≈ 24 µs, is below the
# 62.5 µs sub-step), bounded instead.
ORDER = {"2sep": 2, "lugre": 2, "dahl": 2, "elastoplastic": 2, "none": 2, "gms": 1, "coulomb": None}
E8_BOUND_UM = {"gms": 0.01, "coulomb": 0.15}


@pytest.mark.parametrize("friction_map", [None, SHORT_MAP], ids=["no map", "short-wavelength map"])
@pytest.mark.parametrize("model", pe.FRICTION_MODELS)
def test_each_models_convergence_order(model, friction_map):
    """Rigid axis, reversals, vs 1024 sub-steps, with and without a friction map of 1–5 mm
    wavelengths (the map is taken at the step's predicted midpoint; at its start it made every
    model first order)."""
    b = ProfileBuilder(100.0).hold(0.005).move_to(100.5).hold(0.05).move_to(100.3).hold(0.05).move_to(100.32)
    ref = b.hold(0.1).build()

    def run(n):
        axis = pe.AxisParams(kind="rigid", substeps=n, friction_map=friction_map or pe.FrictionMap())
        return pe.simulate(ref, "p-pi", axis=axis, friction=model, sensors=UNQUANTIZED).x_motor_mm

    truth = run(1024)
    e4, e8, e16 = (np.abs(run(n) - truth).max() for n in (4, 8, 16))
    if ORDER[model] == 2:
        assert e4 / e8 > 3.0 and (e8 / e16 > 2.5 or e16 < 1e-6)  # below 1 nm the 1024-step truth's own error
    elif ORDER[model] == 1:
        assert 1.5 < e8 / e16 < 3.0
    assert e8 < E8_BOUND_UM.get(model, 0.02) * 1e-3


# ---- 2SEP presliding memory -------------------------------------------------------------


def test_2sep_memory_is_in_z1_and_the_total_force_lags_it():
    """Return-point memory is a property of the presliding state z1: a 5 → 7 → 5 µm minor loop
    returns z1 exactly to its values at 7 and 5 µm, cycle after cycle.  The total force follows
    the paper's eq. 19, Ḟ = ż1 + (B·|ẋ|/|S|)·(S − F): a lag that relaxes toward S with travel,
    so its minor loops do not close; the gap is proportional to B (2.0e-3 Nm per loop at the
    default B = 1, 1.9e-4 at 0.1, 1.9e-5 at 0.01)."""
    from presliding_env.friction import dispatch
    from presliding_env.params import build_params

    def loops(b_nm_mm):
        p = build_params(None, pe.TwoSEPParams(b_nm_mm=b_nm_mm))
        s, x, out = np.zeros(L.N_STATE), 0.0, []
        for target in [0.005] + [0.007, 0.005] * 10:
            n = round(abs(target - x) / 1e-5)
            for _ in range(n):
                f = dispatch.friction_advance(s, p, (target - x) / n, 1e-2)
            x = target
            out.append((s[twosep.S_Z1], f))
        return np.array(out)

    default, tenth = loops(1.0), loops(0.1)
    np.testing.assert_array_equal(default[3::2, 0], default[1, 0])  # z1 back at 7 µm every cycle
    np.testing.assert_array_equal(default[4::2, 0], default[2, 0])  # and at 5 µm
    gap, gap_tenth = default[3, 1] - default[1, 1], tenth[3, 1] - tenth[1, 1]
    assert 1e-3 < abs(gap) < 3e-3 and gap_tenth / gap == pytest.approx(0.1, rel=0.1)


FC, K = 0.05, 20.0


def madelung(points, step):
    """Independent reading of Masing's and Madelung's rules on a list of turning points."""

    def virgin(x):
        return math.copysign(FC * (1 - math.exp(-K * abs(x) / FC)), x)

    stack: list[tuple[float, float]] = []
    x = z = 0.0
    d = 0
    out = []
    for target in points:
        dd = 1 if target > x else -1
        if d != 0 and dd != d:
            if len(stack) == L.PRESLIDING_MEMORY_DEPTH:
                del stack[-2:]
            stack.append((x, z))
        d = dd
        n = max(1, int(np.ceil(abs(target - x) / step)))
        dx = (target - x) / n
        for _ in range(n):
            x += dx
            while stack:
                xr, zr = stack[-1]
                xc, zc = stack[-2] if len(stack) >= 2 else (-stack[0][0], -stack[0][1])
                if d * (x - xc) < 0:
                    z = zr + d * 2 * FC * (1 - math.exp(-K * abs(x - xr) / (2 * FC)))
                    break
                del stack[-2 if len(stack) >= 2 else -1 :]
            else:
                z = virgin(x)
            out.append(z)
    return np.array(out)


def presliding_path(points, step=1e-5):
    """z1 of the 2SEP kernels along the turning points (lag switched off: F = z1)."""
    fr = pe.TwoSEPParams(b_nm_mm=1e-9)
    x, f = hysteresis(fr, points, speed_mm_s=1.0, step_mm=step)
    return x, f


NESTED = [0.02, 0.005, 0.012, 0.008, 0.015, -0.01, 0.001, -0.003, 0.03]


def test_2sep_memory_follows_madelungs_rules():
    _, f = presliding_path(NESTED)
    np.testing.assert_allclose(f[1:], madelung(NESTED, 1e-5), atol=2e-9)


def test_2sep_nested_loop_closes_in_one_cycle_and_is_wiped_out():
    """A ±2 µm minor loop inside a branch returns exactly to its start, and past it the force
    is the one of the same path without the minor loop (the loop is forgotten)."""
    x_a, with_loop = presliding_path([0.02, 0.005, 0.007, 0.005, -0.01])
    x_b, without = presliding_path([0.02, 0.005, -0.01])
    at_start = np.flatnonzero(np.isclose(x_a, 0.005, atol=1e-10))[1:]  # the reversal and the return
    assert len(at_start) == 2
    assert with_loop[at_start[0]] == pytest.approx(with_loop[at_start[1]], abs=1e-9)  # closes in one cycle
    np.testing.assert_allclose(with_loop[-1000:], without[-1000:], atol=1e-9)
    # reversal from saturation: the branch of the earlier release (Masing, span 2·Fc)
    x, f = presliding_path([0.02, -0.02])
    i = np.flatnonzero(np.isclose(x, 0.015, atol=1e-10))[-1]  # on the way back
    z_r = FC * (1 - math.exp(-K * 0.02 / FC))  # the virgin curve at the reversal
    assert f[i] == pytest.approx(z_r - 2 * FC * (1 - math.exp(-K * 0.005 / (2 * FC))), abs=1e-9)


def test_2sep_partial_reversal_restarts_at_the_initial_stiffness():
    x, f = presliding_path([0.02, 0.018, 0.0185], step=1e-6)
    i = np.flatnonzero(np.isclose(x, 0.018, atol=1e-10))[-1]  # the reversal point
    slope = (f[i + 1] - f[i]) / (x[i + 1] - x[i])
    assert slope == pytest.approx(K, rel=2e-3)


def test_2sep_memory_overflow_stays_bounded_and_continuous():
    """Twelve nested shrinking reversals (deeper than the memory): forces stay in [−Fc, Fc],
    the memory never exceeds its depth, and no step jumps by more than the forgotten loop."""
    points = [0.02]
    for i in range(12):
        points.append(0.01 + (0.004 / (i + 1)) * (-1) ** i)
    points.append(-0.02)
    x, f = presliding_path(points, step=1e-6)
    assert np.all(np.abs(f) <= FC + 1e-12)
    assert np.max(np.abs(np.diff(f))) < 2e-3
    s = np.zeros(L.N_STATE)
    for dx in np.diff(np.r_[0.0, points]):
        twosep.memory_update(s, twosep.S_MEM, dx, FC, K)
        assert s[twosep.S_MEM + twosep.M_N] <= L.PRESLIDING_MEMORY_DEPTH


def test_fffo_nominal_copies_keep_the_same_memory():
    """The FFFO's observer and nominal 2SEP copies use the same memory kernel: after a partial
    reversal near the target they hold reversal points too."""
    ref = ProfileBuilder(100.0).hold(0.01).move_to(100.02, 20.0).hold(0.05).move_to(100.015, 20.0).hold(0.05).build()
    tr = pe.simulate(ref, "p-pi-fffo")
    n_nominal = tr.final_state[L.FN_MEM + twosep.M_N]
    n_plant = tr.final_state[twosep.S_MEM + twosep.M_N]
    assert n_nominal >= 1 and n_plant >= 1


def test_reference_solver_follows_the_memory():
    """solve_ivp with the closure points as events agrees with the kernels on the 1 s
    five-reversal profile (nested loops included), rigid axis."""
    pytest.importorskip("scipy")
    from presliding_env.reference_solver import reference_simulate

    b = ProfileBuilder(100.0).hold(0.005).move_to(100.5).hold(0.15).move_to(100.3).hold(0.15)
    ref = b.move_to(100.32).hold(0.15).move_to(100.0).hold(0.15).build()
    ref = pe.Reference(ref.x_ref_mm[:1200], ref.dt)
    axis = pe.AxisParams(kind="rigid")
    tr = pe.simulate(ref, "p-pi", axis=axis, friction="2sep", sensors=UNQUANTIZED)
    s, p = prepare(ref, "p-pi", axis, "2sep", UNQUANTIZED)
    x = reference_simulate(s, p, ref.x_ref_mm, rtol=1e-9, atol=1e-11, method="LSODA")
    assert np.abs(tr.x_motor_mm - x).max() < 0.05e-3


# ---- friction along the stroke -----------------------------------------------------------


def test_friction_map_scales_the_table_friction_by_position():
    fmap = pe.FrictionMap(amplitudes=(0.2, 0.0, 0.0), wavelengths_mm=(400.0, 130.0, 40.0), phases=(0.0, 0.0, 0.0))
    np.testing.assert_allclose(fmap.scale([0.0, 100.0, 300.0]), [1.0, 1.2, 0.8])
    axis = pe.AxisParams(friction_map=fmap)
    friction = {}
    for start in (100.0, 300.0):
        for d in (1.0, -1.0):
            tr = pe.simulate(pe.settling_move(0.5 * d, start_mm=start, hold_s=0.02), "p-pi", axis=axis)
            friction[start, d] = np.abs(tr.friction_nm[tr.reference.moves[0].start_step + 20]).item()
    assert friction[100.0, 1.0] / friction[300.0, 1.0] == pytest.approx(1.2 / 0.8, rel=0.02)
    # off by default: the same move at both places meets the same friction
    plain = [
        pe.simulate(pe.settling_move(0.5, start_mm=s, hold_s=0.02), "p-pi").friction_nm[40] for s in (100.0, 300.0)
    ]
    assert plain[0] == pytest.approx(plain[1])


def test_friction_map_draws_are_seeded_and_validated():
    a = pe.FrictionMap.random(np.random.default_rng(3), 0.2)
    assert a == pe.FrictionMap.random(np.random.default_rng(3), 0.2)
    assert a != pe.FrictionMap.random(np.random.default_rng(4), 0.2)
    assert sum(abs(v) for v in a.amplitudes) == pytest.approx(0.2)
    with pytest.raises(ValueError, match=r"Σ\|aᵢ\|"):
        pe.FrictionMap(amplitudes=(0.5, 0.5, 0.0))
    with pytest.raises(ValueError, match=r"wavelengths_mm\[1\]"):
        pe.FrictionMap(wavelengths_mm=(400.0, 0.0, 40.0))
    with pytest.raises(ValueError, match="amplitudes"):
        pe.FrictionMap(amplitudes=(0.1, 0.1))
    with pytest.raises(ValueError, match="friction_map must be a FrictionMap"):
        pe.AxisParams(friction_map=0.2)
    # replayed episode parameters (asdict) rebuild the map
    axis = pe.AxisParams(friction_map=a)
    assert pe.AxisParams(**axis.to_dict()) == axis


def test_robust_and_duty_plants_and_the_env_randomizer_vary_friction_along_the_stroke():
    from presliding_env.benchmark import make_suite as suite
    from presliding_env.envs.axis_env import PreslidingAxisEnv

    robust = suite("robust", seed=0)
    assert all(sc.axis is not None and sc.axis.friction_map.enabled for sc in robust)
    duty = [sc for sc in suite("duty", seed=0) if "robust" in sc.tags]
    assert duty and all(sc.axis.friction_map.enabled for sc in duty)
    env = PreslidingAxisEnv(randomize={"friction_map": (0.1, 0.3)})
    env.reset(seed=5)
    fmap = env.unwrapped.episode.params_info["axis"]["friction_map"]
    assert 0.1 <= sum(abs(v) for v in fmap["amplitudes"]) <= 0.3
    env.reset(seed=5)
    assert env.unwrapped.episode.params_info["axis"]["friction_map"] == fmap
    with pytest.raises(ValueError, match="friction_map"):
        PreslidingAxisEnv(randomize={"friction_map": (0.0, 0.9)})
