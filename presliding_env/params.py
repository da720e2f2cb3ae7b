"""Axis and sensor parameters: frozen, self-validating dataclasses packed for the kernels.

Defaults model the paper's axis (Table 1) — see docs/default-axis.md for the derivation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from . import layout as L
from ._validate import check_choice, check_int, check_range
from .friction import FrictionParams, make_friction
from .friction_map import FrictionMap
from .slots import pack_block

AXIS_KINDS = ("two-mass", "rigid")
FEEDBACK_SENSORS = ("motor", "table")
MAX_NUT_OMEGA_H = 100.0  # largest nut-mode ω·h the two-mass integrator is allowed (see AxisParams)
MAX_BEARING_OMEGA_H = 10.0  # largest ω·h of the bearings' presliding spring (see AxisParams)


@dataclass(frozen=True)
class AxisParams:
    """Mechanics of the ball-screw axis, in motor-torque-equivalent units (mm, Nm, s).

    =====================  =========  ========  ============================================
    field                  unit       default   meaning / allowed range
    =====================  =========  ========  ============================================
    kind                   –          two-mass  "two-mass" (backlash, encoder on motor) or "rigid"
    motor_inertia          Nm·s²/mm   1.5e-5    rotor + screw, (0, 1]
    table_inertia          Nm·s²/mm   1.6e-5    table + payload (≈5 kg), (0, 1]
    screw_stiffness_nm_mm  Nm/mm      200       axial nut/screw stiffness, (0, 1e5]
    screw_damping          Nm·s/mm    4e-3      nut/screw damping (ζ≈0.05), [0, 1]
    backlash_mm            mm         0.02      total dead zone in the nut, [0, 1]
    table_viscous          Nm·s/mm    3e-4      viscous friction of nut, seals and guides, [0, 1]
    motor_viscous          Nm·s/mm    7.5e-5    viscous friction of motor and bearings, [0, 1]
    bearing_friction_nm    Nm         0.005     Dahl friction level in the motor bearings, [0, 1.9]
    bearing_stiffness      Nm/mm      20        Dahl rest stiffness of the bearings, (0, 1e5]
    torque_limit_nm        Nm         1.9       actuator saturation, (0, 100]
    stroke_min_mm          mm         0         lower end stop
    stroke_max_mm          mm         400       upper end stop, > stroke_min_mm
    max_speed_mm_s         mm/s       1480      velocity reference limit, (0, 1e5]
    control_period_s       s          5e-4      sampling time, [1e-5, 0.1]
    substeps               –          8         plant sub-steps per control period, [1, 10000]
    contact_refine         –          4         two-mass: each sub-step split in this many for 20 ms
                                                from a nut contact change (impacts), [1, 64]; 1 = off
    friction_map           –          off       FrictionMap: table friction scale along the stroke
    =====================  =========  ========  ============================================

    The total viscous damping 3.75e-4 is 1.2·m·Ki/Kp: the paper identifies its plant as a
    first-order element 1/(m·s + c) and its PI zero Ki/Kp = 10 1/s sits near c/m
    (``docs/default-axis.md``).  That loss is high: 0.19 Nm (29 % of the rated 0.64 Nm) at
    500 mm/s and 0.56 Nm (87 %) at 1480 mm/s; the value is kept for the linear design it implies,
    not for its loss torque.

    For ``kind="rigid"`` the two inertias add up to one mass carrying both frictions and
    the backlash and screw fields are ignored.
    """

    kind: str = "two-mass"
    motor_inertia: float = 1.5e-5
    table_inertia: float = 1.6e-5
    screw_stiffness_nm_mm: float = 200.0
    screw_damping: float = 4e-3
    backlash_mm: float = 0.02
    table_viscous: float = 3e-4
    motor_viscous: float = 7.5e-5
    bearing_friction_nm: float = 0.005
    bearing_stiffness: float = 20.0
    torque_limit_nm: float = 1.9
    stroke_min_mm: float = 0.0
    stroke_max_mm: float = 400.0
    max_speed_mm_s: float = 1480.0
    control_period_s: float = 5e-4
    substeps: int = 8
    contact_refine: int = 4
    friction_map: FrictionMap = FrictionMap()

    def __post_init__(self) -> None:
        o = "AxisParams"
        s = object.__setattr__
        check_choice(o, "kind", self.kind, AXIS_KINDS)
        s(self, "motor_inertia", check_range(o, "motor_inertia", self.motor_inertia, 0, 1, low_open=True))
        s(self, "table_inertia", check_range(o, "table_inertia", self.table_inertia, 0, 1, low_open=True))
        s(
            self,
            "screw_stiffness_nm_mm",
            check_range(o, "screw_stiffness_nm_mm", self.screw_stiffness_nm_mm, 0, 1e5, low_open=True),
        )
        s(self, "screw_damping", check_range(o, "screw_damping", self.screw_damping, 0, 1))
        s(self, "backlash_mm", check_range(o, "backlash_mm", self.backlash_mm, 0, 1, unit="mm"))
        s(self, "table_viscous", check_range(o, "table_viscous", self.table_viscous, 0, 1))
        s(self, "motor_viscous", check_range(o, "motor_viscous", self.motor_viscous, 0, 1))
        s(self, "bearing_friction_nm", check_range(o, "bearing_friction_nm", self.bearing_friction_nm, 0, 1.9))
        s(
            self,
            "bearing_stiffness",
            check_range(o, "bearing_stiffness", self.bearing_stiffness, 0, 1e5, low_open=True),
        )
        s(self, "torque_limit_nm", check_range(o, "torque_limit_nm", self.torque_limit_nm, 0, 100, low_open=True))
        s(self, "stroke_min_mm", check_range(o, "stroke_min_mm", self.stroke_min_mm, -1e4, 1e4))
        s(
            self,
            "stroke_max_mm",
            check_range(o, "stroke_max_mm", self.stroke_max_mm, self.stroke_min_mm, 1e4, low_open=True),
        )
        s(self, "max_speed_mm_s", check_range(o, "max_speed_mm_s", self.max_speed_mm_s, 0, 1e5, low_open=True))
        s(self, "control_period_s", check_range(o, "control_period_s", self.control_period_s, 1e-5, 0.1, unit="s"))
        s(self, "substeps", check_int(o, "substeps", self.substeps, 1, 10000))
        s(self, "contact_refine", check_int(o, "contact_refine", self.contact_refine, 1, 64))
        if isinstance(self.friction_map, dict):  # as written by asdict() (replayed episode parameters)
            s(self, "friction_map", FrictionMap(**self.friction_map))
        if not isinstance(self.friction_map, FrictionMap):
            raise ValueError(f"{o}.friction_map must be a FrictionMap, got {type(self.friction_map).__name__}")
        if self.kind == "two-mass":
            self._check_nut_mode_resolved()
        self._check_bearing_mode_resolved()

    def _check_nut_mode_resolved(self) -> None:
        """The sub-step must resolve the nut mode: ω·h ≤ MAX_NUT_OMEGA_H.

        Past that the split-at-contact midpoint scheme gains energy at nut impacts (measured:
        ω·h = 150 with 1e-8 inertias and a 3e4 Nm/mm screw under switching torque ends with
        1e9 Nm·mm more energy than the motor supplied; ω·h ≤ 100 stayed passive in every case
        tried, ``tests/test_energy.py``)."""
        omega = math.sqrt(self.screw_stiffness_nm_mm * (1.0 / self.motor_inertia + 1.0 / self.table_inertia))
        h = self.control_period_s / self.substeps
        if omega * h > MAX_NUT_OMEGA_H:
            need = math.ceil(omega * self.control_period_s / MAX_NUT_OMEGA_H)
            raise ValueError(
                f"AxisParams: the nut mode ω = sqrt(screw_stiffness_nm_mm·(1/motor_inertia + 1/table_inertia)) = "
                f"{omega:.3g} rad/s is too fast for substeps={self.substeps} (ω·h = {omega * h:.3g}; allowed ≤ "
                f"{MAX_NUT_OMEGA_H:g}, where the integrator stays passive); use substeps ≥ {need}, "
                "a softer screw or more inertia"
            )

    def _check_bearing_mode_resolved(self) -> None:
        """The sub-step must resolve the bearings' presliding spring: ω_b·h ≤ MAX_BEARING_OMEGA_H,
        ω_b = sqrt(bearing_stiffness / m), m the inertia the bearings hold (the motor's, or the
        whole axis when rigid).  A rigid axis at bearing_stiffness 1e5 Nm/mm and one sub-step
        (ω_b·h = 28) was reported to end with 0.005 Nm·mm more energy than the motor supplied; the
        default axis has ω_b·h = 0.07."""
        m = self.motor_inertia + (self.table_inertia if self.kind == "rigid" else 0.0)
        omega = math.sqrt(self.bearing_stiffness / m)
        h = self.control_period_s / self.substeps
        if omega * h > MAX_BEARING_OMEGA_H:
            need = math.ceil(omega * self.control_period_s / MAX_BEARING_OMEGA_H)
            held = "motor_inertia + table_inertia" if self.kind == "rigid" else "motor_inertia"
            fix = f"use substeps ≥ {need}, " if need <= 10000 else "use "
            raise ValueError(
                f"AxisParams: the bearings' presliding mode ω = sqrt(bearing_stiffness/({held})) = {omega:.3g} rad/s "
                f"is too fast for substeps={self.substeps} (ω·h = {omega * h:.3g}; allowed ≤ {MAX_BEARING_OMEGA_H:g}); "
                f"{fix}a softer bearing_stiffness or a larger {held.split(' ')[0]}"
            )

    @property
    def total_inertia(self) -> float:
        return self.motor_inertia + self.table_inertia

    @property
    def total_viscous(self) -> float:
        return self.motor_viscous + self.table_viscous

    def replace(self, **changes: Any) -> AxisParams:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def kind_code(self) -> int:
        """The kernels' axis kind: ``layout.AXIS_TWO_MASS`` or ``layout.AXIS_RIGID``."""
        return L.AXIS_TWO_MASS if self.kind == "two-mass" else L.AXIS_RIGID

    def pack_into(self, p: np.ndarray) -> None:
        pack_block(L.PARAMS, "limits", self, p)
        pack_block(L.PARAMS, "axis", self, p)
        pack_block(L.PARAMS, "friction_map", self, p)


@dataclass(frozen=True)
class SensorParams:
    """What the drive measures.

    ========================  =====  =======  ===========================================
    field                     unit   default  meaning / allowed range
    ========================  =====  =======  ===========================================
    encoder_counts_per_rev    –      65536    16-bit motor encoder, [1, 2^31]
    lead_mm                   mm     20       ball-screw lead, (0, 1000]
    quantize                  –      True     round the motor position to encoder counts
    velocity_filter_s         s      0        first-order filter on the difference velocity, [0, 1]
    delay_steps               –      0        computation delay, 0 or 1 control period
    noise_std_mm              mm     0        Gaussian position noise before quantization, [0, 1]
    feedback                  –      motor    "motor": rotary encoder on the motor (the paper's);
                                              "table": a linear scale on the table
    scale_resolution_mm       mm     1e-4     linear-scale resolution (feedback="table"), (0, 0.1]
    ========================  =====  =======  ===========================================

    Resolution = lead_mm / encoder_counts_per_rev ≈ 0.305 µm by default.  With
    ``feedback="table"`` the controllers close the loop on the table position (through the
    backlash), quantized to ``scale_resolution_mm``.
    """

    encoder_counts_per_rev: int = 65536
    lead_mm: float = 20.0
    quantize: bool = True
    velocity_filter_s: float = 0.0
    delay_steps: int = 0
    noise_std_mm: float = 0.0
    feedback: str = "motor"
    scale_resolution_mm: float = 1e-4

    def __post_init__(self) -> None:
        o = "SensorParams"
        s = object.__setattr__
        s(self, "encoder_counts_per_rev", check_int(o, "encoder_counts_per_rev", self.encoder_counts_per_rev, 1, 2**31))
        s(self, "lead_mm", check_range(o, "lead_mm", self.lead_mm, 0, 1000, low_open=True, unit="mm"))
        if not isinstance(self.quantize, bool | np.bool_):
            raise ValueError(f"SensorParams.quantize must be True or False, got {self.quantize!r}")
        s(self, "velocity_filter_s", check_range(o, "velocity_filter_s", self.velocity_filter_s, 0, 1, unit="s"))
        s(self, "delay_steps", check_int(o, "delay_steps", self.delay_steps, 0, 1))
        s(self, "noise_std_mm", check_range(o, "noise_std_mm", self.noise_std_mm, 0, 1, unit="mm"))
        check_choice(o, "feedback", self.feedback, FEEDBACK_SENSORS)
        s(
            self,
            "scale_resolution_mm",
            check_range(o, "scale_resolution_mm", self.scale_resolution_mm, 0, 0.1, low_open=True, unit="mm"),
        )

    @property
    def resolution_mm(self) -> float:
        """Resolution of the feedback sensor [mm]: the motor encoder's count, or the scale's."""
        if self.feedback == "table":
            return self.scale_resolution_mm
        return self.lead_mm / self.encoder_counts_per_rev

    @property
    def feedback_code(self) -> float:
        return 1.0 if self.feedback == "table" else 0.0

    def replace(self, **changes: Any) -> SensorParams:
        return replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @property
    def packed_resolution_mm(self) -> float:
        """Quantization step the kernels use: the resolution, or 0 without quantization."""
        return self.resolution_mm if self.quantize else 0.0

    def pack_into(self, p: np.ndarray) -> None:
        pack_block(L.PARAMS, "sensor", self, p)


def pack_friction_into(p: np.ndarray, friction: FrictionParams) -> None:
    block = friction.pack()
    if block.size > L.FRICTION_PARAM_SLOTS:  # pragma: no cover - guarded by the models' own limits
        raise ValueError(f"friction parameter block too large ({block.size} > {L.FRICTION_PARAM_SLOTS})")
    p[L.FP0 : L.FP0 + L.FRICTION_PARAM_SLOTS] = 0.0
    p[L.FP0 : L.FP0 + block.size] = block


def build_params(
    axis: AxisParams | None = None,
    friction: FrictionParams | str | dict[str, Any] | None = "2sep",
    sensors: SensorParams | None = None,
    controller: Any = None,
) -> np.ndarray:
    """Pack everything fixed during an episode into one float64 parameter array."""
    p = np.zeros(L.N_PARAMS, dtype=np.float64)
    (axis or AxisParams()).pack_into(p)
    (sensors or SensorParams()).pack_into(p)
    pack_friction_into(p, make_friction(friction))
    if controller is not None:
        controller.pack_into(p)
    return p


def initial_state(params: np.ndarray, position_mm: float) -> np.ndarray:
    """State at rest at ``position_mm``: virgin friction, nut centred in its backlash."""
    pos = check_range("initial_state", "position_mm", position_mm, params[L.X_MIN], params[L.X_MAX], unit="mm")
    s = np.zeros(L.N_STATE, dtype=np.float64)
    s[L.X_M] = pos
    s[L.X_T] = pos
    return s
