"""Slots of the flat float64 arrays the numba kernels work on, declared once per component.

One closed loop (plant + friction + sensors + controller) is described by two arrays:

* ``state`` (length :data:`N_STATE`): everything that changes over time;
* ``params`` (length :data:`N_PARAMS`): everything fixed during an episode.

Each component declares its block in :data:`STATE` / :data:`PARAMS` (see
:mod:`presliding_env.slots`); the indices are handed out in declaration order, and a
parameter slot names the attribute of the component's parameter object that fills it, so
packing (``AxisParams.pack_into`` and friends) follows from the declaration.  The module
constants below are those indices — numba freezes them as compile-time constants, so
indexing by name costs nothing in the kernels.  ``tests/test_layout.py`` holds every
constant equal to its declaration.

The controller-side blocks come first: a controller used on its own
(:meth:`presliding_env.control.Controller.bind`) allocates only ``STATE.end("fffo")`` and
``PARAMS.end("fffo")`` slots.  Friction models own the ``table_friction`` runs and lay
out their own slots in them (:func:`presliding_env.friction.base.param_slots`).  Batches are
2-D arrays with one row per loop.
"""

from .slots import Layout

# ---- state -------------------------------------------------------------------------
STATE = Layout("state")
X_MEAS, X_MEAS_PREV, V_MEAS, V_MEAS_PREV, SENSOR_READY = STATE.block(
    "sensor",
    "X_MEAS",  # encoder position [mm]
    "X_MEAS_PREV",  # encoder position of the previous sample [mm]
    "V_MEAS",  # encoder-derived (optionally filtered) velocity [mm/s]
    "V_MEAS_PREV",
    "SENSOR_READY",  # 1.0 once the encoder has been read once
)
U_PENDING, U_APPLIED = STATE.block(
    "actuator",
    "U_PENDING",  # torque computed but not yet applied (one-sample delay) [Nm]
    "U_APPLIED",  # torque acting on the plant during the last period [Nm]
)
U_BASE, INT_V, INT_X, V_CMD, SATURATED, X_REF_PREV, X_RAW_PREV = STATE.block(
    "controller",
    "U_BASE",  # reference controller output before the residual [Nm]
    "INT_V",  # velocity-loop integrator [Nm]
    "INT_X",  # outer-loop integrator (PI-PI) [mm/s]
    "V_CMD",  # velocity reference from the outer loop [mm/s]
    "SATURATED",  # 1.0 if the last command was clipped to the torque limit
    "X_REF_PREV",  # position reference of the previous period [mm] (the trajectory's, 2-DOF)
    "X_RAW_PREV",  # the reference itself in the previous period [mm] (never the trajectory's)
)
(
    TG_R,
    TG_W,
    TG_A,
    TG_READY,
    LD_XREF,
    LD_DIR,
    LD_OFFSET,
    LD_CREEP,
    PV_AHEAD,
    PV_PREV,
    PV_AHEAD_PREV,
    PV_STILL,
    PV_PLAN,
) = STATE.block(
    "trajectory",  # 2-DOF: the acceleration-limited trajectory the loop tracks (control.trajectory_step)
    "TG_R",  # its position [mm]
    "TG_W",  # its velocity [mm/s]
    "TG_A",  # its acceleration over the last period [mm/s^2]
    "TG_READY",  # 1.0 once started at the reference
    "LD_XREF",  # landing: the reference of the previous period [mm]
    "LD_DIR",  # direction of the reference's last motion (+1 / -1)
    "LD_OFFSET",  # how far short of a holding reference the trajectory aims now [mm]
    "LD_CREEP",  # 1.0 once the trajectory has reached its short target (the offset then decays)
    "PV_AHEAD",  # preview: the reference TG_PREVIEW periods ahead, set by the caller [mm]
    "PV_PREV",  # the reference of the previous period [mm]
    "PV_AHEAD_PREV",  # the look-ahead point of the previous period [mm]
    "PV_STILL",  # periods since the look-ahead point last moved
    "PV_PLAN",  # the braking rate chosen once the look-ahead point stopped [mm/s^2] (0 = not yet)
)
(
    ID_X2,
    ID_U1,
    ID_RUN,
    ID_SAA,
    ID_SAS,
    ID_SAU,
    ID_SSU,
    ID_N,
    ID_J,
    ID_FC,
    ID_UF,
    ID_AF,
    ID_SF,
) = STATE.block(
    "identification",  # 2-DOF: online least squares of inertia and Coulomb level (control.identify_step)
    "ID_X2",  # encoder position two samples back [mm]
    "ID_U1",  # torque applied the period before last [Nm]
    "ID_RUN",  # periods since the applied torque last changed sign
    "ID_SAA",  # sums over the accepted samples: a·a, a·s, a·u, s·u (s = sign of the velocity)
    "ID_SAS",
    "ID_SAU",
    "ID_SSU",
    "ID_N",  # accepted samples: the fit's s·s sum (the sign counted as ±1)
    "ID_J",  # inertia estimate [Nm s^2/mm] (0 until the first sample)
    "ID_FC",  # Coulomb level estimate [Nm]
    "ID_UF",  # torque, acceleration and velocity sign, each through the same low-pass
    "ID_AF",
    "ID_SF",
)
DD_MODE, DD_WAIT, DD_EXPECT, DD_DX0, DD_UPREV, DD_BUSY = STATE.block(
    "delay_detection",  # delay fallback: the computation delay read off the first torque step from rest
    "DD_MODE",  # 0 not known yet, 1 no delay (the loop as configured), 2 delayed (the delay-safe loop)
    "DD_WAIT",  # 1.0 in the period after a qualifying torque step: its response is read now
    "DD_EXPECT",  # the step's displacement change without delay, ½·Δu/J·Ts² [mm]
    "DD_DX0",  # the encoder displacement of the step's own period [mm]
    "DD_UPREV",  # the torque commanded in the previous period [Nm]
    "DD_BUSY",  # periods the encoder must still stay at rest before a step qualifies
)
# FFFO: observer copy driven by the P-loop output, and nominal model driven by the encoder;
# each 2SEP copy keeps its presliding memory (friction.twosep: z1, direction, travel, stack)
PRESLIDING_MEMORY_DEPTH = 8  # reversal points the 2SEP presliding memory holds
PRESLIDING_MEMORY_SLOTS = 4 + 2 * PRESLIDING_MEMORY_DEPTH
FO_MEM = STATE.run("fffo_observer_memory", "FO_MEM", PRESLIDING_MEMORY_SLOTS)
FN_MEM = STATE.run("fffo_nominal_memory", "FN_MEM", PRESLIDING_MEMORY_SLOTS)
FO_FHAT, FN_F, FO_RESID = STATE.block(
    "fffo",
    "FO_FHAT",  # observed friction fed forward [Nm]
    "FN_F",  # nominal friction at the measured velocity [Nm]
    "FO_RESID",  # friction residual f of the paper's eq. 18 [Nm]
)
X_M, V_M, X_T, V_T, TIME, END_STOP, FRICTION_NM, COUPLING_NM, REFINE = STATE.block(
    "plant",
    "X_M",  # motor/screw side position [mm] (table-equivalent; the encoder sits here)
    "V_M",  # motor side velocity [mm/s]
    "X_T",  # table position [mm]
    "V_T",  # table velocity [mm/s]
    "TIME",  # simulated time [s]
    "END_STOP",  # 1.0 once the table has hit an end stop
    "FRICTION_NM",  # table friction force after the last sub-step [Nm]
    "COUPLING_NM",  # nut force between motor side and table [Nm]
    "REFINE",  # sub-steps left to run refined after the last nut contact change
)
FRICTION_STATE_SLOTS = 40
FT0 = STATE.run("table_friction", "FT0", FRICTION_STATE_SLOTS)  # the friction model's own slots
(FB0,) = STATE.block("bearing", "FB0")  # motor-bearing Dahl friction force [Nm]
N_STATE = STATE.size

# ---- params ------------------------------------------------------------------------
PARAMS = Layout("params")
TS, U_MAX, V_MAX = PARAMS.block(
    "limits",  # from AxisParams; read by the controller too
    ("TS", "control_period_s"),  # control period [s]
    ("U_MAX", "torque_limit_nm"),  # torque limit [Nm]
    ("V_MAX", "max_speed_mm_s"),  # max axis speed, limits the velocity reference [mm/s]
)
CTRL, KP, KI, PGAIN, IGAIN, ANTIWINDUP, AG_KV, AG_C, AG_LIMIT = PARAMS.block(
    "controller",
    ("CTRL", "kind"),  # CTRL_NONE, CTRL_PPI, CTRL_PIPI or CTRL_FFFO
    ("KP", "kp"),  # velocity-loop proportional gain [Nm/(mm/s)]
    ("KI", "ki"),  # velocity-loop integral gain [Nm/mm]
    ("PGAIN", "p"),  # position-loop gain [1/s]
    ("IGAIN", "outer_integral_gain"),  # position-loop integral gain [1/s^2] (PI-PI)
    ("ANTIWINDUP", "antiwindup"),  # 1.0 = conditional integration while saturated
    ("AG_KV", "approach_kv"),  # approach gain while the reference holds [Nm/(mm/s)] (0 = off)
    ("AG_C", "approach_c"),  # its velocity command per mm of error [1/s]
    ("AG_LIMIT", "approach_limit_nm"),  # its torque limit [Nm]
)
# fmt: off
(
    TG_ACCEL, FF_M, FF_C, FF_FC, LD_MM, LD_TAU, ID_ON, ID_PRIOR,
    TG_PREVIEW, TG_PREVIEW_ACCEL, TG_ZOH, TG_PLAN, ID_FC_ON, BG_SHARE, BG_MM,
) = (
    PARAMS.block(
        "two_dof",  # 2-DOF feed-forward from the nominal model (0 = off)
        ("TG_ACCEL", "trajectory_accel_mm_s2"),  # acceleration limit of the tracked trajectory [mm/s^2]
        ("FF_M", "ff_inertia"),  # torque feed-forward: inertia x trajectory acceleration [Nm s^2/mm]
        ("FF_C", "ff_viscous"),  # + viscous x trajectory velocity [Nm s/mm]
        ("FF_FC", "ff_coulomb_nm"),  # + Coulomb level x tanh(velocity / 1 mm/s) [Nm]
        ("LD_MM", "landing_offset_mm"),  # the trajectory stops this far short of a holding reference [mm] (0 = off)
        ("LD_TAU", "landing_tau_s"),  # ... then closes the offset with this time constant [s]
        ("ID_ON", "identify_inertia"),  # 1.0 = feed-forward and trajectory from the online estimate
        ("ID_PRIOR", "identify_prior_samples"),  # weight of the nominal model, in samples
        ("TG_PREVIEW", "trajectory_preview_periods"),  # the trajectory chases the reference this far ahead
        ("TG_PREVIEW_ACCEL", "trajectory_preview_accel_mm_s2"),  # ... floor of its braking onto it (0 = TG_ACCEL)
        ("TG_ZOH", "trajectory_zoh"),  # 1.0 = the trajectory moves as the plant under a held torque (trapezoid)
        ("TG_PLAN", "trajectory_brake_plan"),  # 1.0 = braking onto a stopped look-ahead decided once per move
        ("ID_FC_ON", "identify_coulomb"),  # 1.0 = the Coulomb level from the estimate too (0 = the nominal one)
        ("BG_SHARE", "brake_guard_share"),  # braking guard: trips when stopping needs this share of the limit
        ("BG_MM", "brake_guard_margin_mm"),  # ... to stop within this past the stopped look-ahead point [mm]
    )
)
# fmt: on
DD_ON, DD_STEP, DD_RATIO, DD_REST_MM, DD_REST_PERIODS, DD_KP, DD_P, DD_TAU, DD_DEADBAND, DD_SCHED, DD_VFF = (
    PARAMS.block(
        "delay_fallback",  # detect a one-period computation delay and fall back to a delay-safe loop (0 = off)
        ("DD_ON", "delay_fallback"),  # 1.0 = on
        ("DD_STEP", "delay_step_nm"),  # a torque step of at least this much qualifies [Nm]
        ("DD_RATIO", "delay_ratio"),  # response over the undelayed one at or above this: no delay
        ("DD_REST_MM", "delay_rest_mm"),  # "at rest": the encoder moved at most this much per period [mm]
        ("DD_REST_PERIODS", "delay_rest_periods"),  # ... for this many periods before the step
        ("DD_KP", "delay_safe_kp"),  # the delay-safe loop: velocity-loop kp [Nm/(mm/s)]
        ("DD_P", "delay_safe_p"),  # ... position gain [1/s]
        ("DD_TAU", "delay_safe_residual_filter_s"),  # ... FFFO residual filter [s]
        ("DD_DEADBAND", "delay_safe_fffo_deadband_mm"),  # ... no FFFO torque while holding within this [mm]
        ("DD_SCHED", "delay_safe_inertia_schedule"),  # 1.0 = ... its kp, ki × max(1, feed-forward J / nominal J)
        ("DD_VFF", "delay_safe_velocity_ff"),  # ... this share of the reference's velocity fed forward
    )
)
NOM_M, NOM_C, NOM_F_TAU, NOM_FC, NOM_FS, NOM_VS, NOM_DELTA, NOM_K, NOM_B = PARAMS.block(
    "fffo",  # the observer's identified (nominal) model
    ("NOM_M", "nominal_inertia"),  # [Nm s^2/mm]
    ("NOM_C", "nominal_viscous"),  # [Nm s/mm]
    ("NOM_F_TAU", "residual_filter_s"),  # residual low-pass time constant [s] (0 = unfiltered)
    ("NOM_FC", "nominal.fc_nm"),  # nominal 2SEP parameters
    ("NOM_FS", "nominal.fs_nm"),
    ("NOM_VS", "nominal.vs_mm_s"),
    ("NOM_DELTA", "nominal.delta"),
    ("NOM_K", "nominal.k_nm_mm"),
    ("NOM_B", "nominal.b_nm_mm"),
)
(
    AXIS_KIND,
    M_MOTOR,
    M_TABLE,
    K_SCREW,
    C_SCREW,
    BACKLASH,
    VISC_T,
    VISC_M,
    X_MIN,
    X_MAX,
    SUBSTEPS,
    CONTACT_REFINE,
    FB_FC,
    FB_SIGMA,
) = PARAMS.block(
    "axis",
    ("AXIS_KIND", "kind_code"),  # AXIS_RIGID or AXIS_TWO_MASS
    ("M_MOTOR", "motor_inertia"),  # motor+screw inertia [Nm s^2/mm]
    ("M_TABLE", "table_inertia"),  # table inertia [Nm s^2/mm]
    ("K_SCREW", "screw_stiffness_nm_mm"),  # nut/screw axial stiffness [Nm/mm]
    ("C_SCREW", "screw_damping"),  # nut/screw damping [Nm s/mm]
    ("BACKLASH", "backlash_mm"),  # total dead zone [mm]
    ("VISC_T", "table_viscous"),  # viscous friction on the table [Nm s/mm]
    ("VISC_M", "motor_viscous"),  # viscous friction on the motor side [Nm s/mm]
    ("X_MIN", "stroke_min_mm"),  # end stops [mm]
    ("X_MAX", "stroke_max_mm"),
    ("SUBSTEPS", "substeps"),  # plant sub-steps per control period
    ("CONTACT_REFINE", "contact_refine"),  # sub-step split for 20 ms from a nut contact change
    ("FB_FC", "bearing_friction_nm"),  # bearing Dahl friction level [Nm] (0 disables)
    ("FB_SIGMA", "bearing_stiffness"),  # bearing Dahl stiffness [Nm/mm]
)
(FMAP_ON, FMAP_A0, FMAP_A1, FMAP_A2, FMAP_K0, FMAP_K1, FMAP_K2, FMAP_P0, FMAP_P1, FMAP_P2) = PARAMS.block(
    "friction_map",  # table friction scale along the stroke (friction_map.FrictionMap)
    ("FMAP_ON", "friction_map.enabled_code"),
    ("FMAP_A0", "friction_map.a0"),  # amplitudes
    ("FMAP_A1", "friction_map.a1"),
    ("FMAP_A2", "friction_map.a2"),
    ("FMAP_K0", "friction_map.k0"),  # wavenumbers 2π/λ [1/mm]
    ("FMAP_K1", "friction_map.k1"),
    ("FMAP_K2", "friction_map.k2"),
    ("FMAP_P0", "friction_map.p0"),  # phases [rad]
    ("FMAP_P1", "friction_map.p1"),
    ("FMAP_P2", "friction_map.p2"),
)
ENC_RES, VEL_TAU, DELAY, NOISE_STD, FEEDBACK_TABLE = PARAMS.block(
    "sensor",
    ("ENC_RES", "packed_resolution_mm"),  # position sensor resolution [mm/count], 0 = no quantization
    ("VEL_TAU", "velocity_filter_s"),  # velocity filter time constant [s], 0 = raw difference
    ("DELAY", "delay_steps"),  # 1.0 = one-sample computation delay
    ("NOISE_STD", "noise_std_mm"),  # encoder noise standard deviation [mm]
    ("FEEDBACK_TABLE", "feedback_code"),  # 1.0 = the position sensor is a linear scale on the table
)
FRICTION_PARAM_SLOTS = 40
FP0 = PARAMS.run("table_friction", "FP0", FRICTION_PARAM_SLOTS)  # FP0 holds the model id, then its fields
N_PARAMS = PARAMS.size

CTRL_NONE, CTRL_PPI, CTRL_PIPI, CTRL_FFFO = 0, 1, 2, 3
AXIS_RIGID, AXIS_TWO_MASS = 0, 1
