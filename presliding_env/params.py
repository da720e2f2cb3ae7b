"""Axis and sensor parameters: frozen, self-validating dataclasses packed for the kernels.

Defaults model the paper's axis (Table 1) — see docs/default-axis.md for the derivation.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np

from . import layout as L
from ._validate import check_range
from .fields import documented, param, validate_fields
from .friction import FrictionParams, make_friction
from .friction_map import FrictionMap
from .slots import pack_block

AXIS_KINDS = ("two-mass", "rigid")
FEEDBACK_SENSORS = ("motor", "table")
MAX_NUT_OMEGA_H = 100.0  # largest nut-mode ω·h the two-mass integrator is allowed (see AxisParams)
MAX_BEARING_OMEGA_H = 10.0  # largest ω·h of the bearings' presliding spring (see AxisParams)


@documented
@dataclass(frozen=True)
class AxisParams:
    """Mechanics of the ball-screw axis, in motor-torque-equivalent units (mm, Nm, s).

    {fields}

    The total viscous damping 3.75e-4 is 1.2·m·Ki/Kp: the paper identifies its plant as a
    first-order element 1/(m·s + c) and its PI zero Ki/Kp = 10 1/s sits near c/m
    (``docs/default-axis.md``).  That loss is high: 0.19 Nm (29 % of the rated 0.64 Nm) at
    500 mm/s and 0.56 Nm (87 %) at 1480 mm/s; the value is kept for the linear design it implies,
    not for its loss torque.

    For ``kind="rigid"`` the two inertias add up to one mass carrying both frictions and
    the backlash and screw fields are ignored.
    """

    kind: str = param(
        "two-mass", '"two-mass" (backlash, encoder on motor) or "rigid"', kind="choice", choices=AXIS_KINDS,
        range_text=" ",
    )  # fmt: skip
    motor_inertia: float = param(1.5e-5, "rotor + screw", "Nm·s²/mm", low=0, high=1, low_open=True)
    table_inertia: float = param(1.6e-5, "table + payload (≈5 kg)", "Nm·s²/mm", low=0, high=1, low_open=True)
    screw_stiffness_nm_mm: float = param(200.0, "axial nut/screw stiffness", "Nm/mm", low=0, high=1e5, low_open=True)
    screw_damping: float = param(4e-3, "nut/screw damping (ζ≈0.05)", "Nm·s/mm", low=0, high=1)
    backlash_mm: float = param(0.02, "total dead zone in the nut", "mm", low=0, high=1)
    table_viscous: float = param(3e-4, "viscous friction of nut, seals and guides", "Nm·s/mm", low=0, high=1)
    motor_viscous: float = param(7.5e-5, "viscous friction of motor and bearings", "Nm·s/mm", low=0, high=1)
    bearing_friction_nm: float = param(0.005, "Dahl friction level in the motor bearings", "Nm", low=0, high=1.9)
    bearing_stiffness: float = param(
        20.0, "Dahl rest stiffness of the bearings", "Nm/mm", low=0, high=1e5, low_open=True
    )
    torque_limit_nm: float = param(1.9, "actuator saturation", "Nm", low=0, high=100, low_open=True)
    stroke_min_mm: float = param(0.0, "lower end stop", "mm", low=-1e4, high=1e4)
    stroke_max_mm: float = param(
        400.0, "upper end stop", "mm", low_field="stroke_min_mm", low_open=True, high=1e4,
        range_text="(stroke_min_mm, 1e4]",
    )  # fmt: skip
    max_speed_mm_s: float = param(1480.0, "velocity reference limit", "mm/s", low=0, high=1e5, low_open=True)
    control_period_s: float = param(5e-4, "sampling time", "s", low=1e-5, high=0.1)
    substeps: int = param(16, "plant sub-steps per control period", low=1, high=10000)
    contact_refine: int = param(
        8, "two-mass: sub-step split after a nut contact change (impacts); 1 = off",
        low=1, high=64,
    )  # fmt: skip
    friction_map: FrictionMap = param(
        FrictionMap(), "FrictionMap: table friction scale along the stroke", kind="custom", default_text="off"
    )

    def __post_init__(self) -> None:
        o = "AxisParams"
        s = object.__setattr__
        validate_fields(self)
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
        if not omega * h <= MAX_NUT_OMEGA_H:  # also an infinite ω (a vanishing inertia)
            fix = self._substeps_hint(omega, MAX_NUT_OMEGA_H)
            raise ValueError(
                f"AxisParams: the nut mode ω = sqrt(screw_stiffness_nm_mm·(1/motor_inertia + 1/table_inertia)) = "
                f"{omega:.3g} rad/s is too fast for substeps={self.substeps} (ω·h = {omega * h:.3g}; allowed ≤ "
                f"{MAX_NUT_OMEGA_H:g}, where the integrator stays passive); {fix}a softer screw or more inertia"
            )

    def _substeps_hint(self, omega: float, max_omega_h: float) -> str:
        """ "use substeps ≥ N, " where a sub-step count (at most the allowed 10000) resolves ω, else "use "."""
        need = omega * self.control_period_s / max_omega_h
        return f"use substeps ≥ {math.ceil(need)}, " if need <= 10000 else "use "

    def _check_bearing_mode_resolved(self) -> None:
        """The sub-step must resolve the bearings' presliding spring: ω_b·h ≤ MAX_BEARING_OMEGA_H,
        ω_b = sqrt(bearing_stiffness / m), m the inertia the bearings hold (the motor's, or the
        whole axis when rigid).  A rigid axis at bearing_stiffness 1e5 Nm/mm and one sub-step
        (ω_b·h = 28) was reported to end with 0.005 Nm·mm more energy than the motor supplied; the
        default axis has ω_b·h = 0.07."""
        m = self.motor_inertia + (self.table_inertia if self.kind == "rigid" else 0.0)
        omega = math.sqrt(self.bearing_stiffness / m)
        h = self.control_period_s / self.substeps
        if not omega * h <= MAX_BEARING_OMEGA_H:  # also an infinite ω (a vanishing inertia)
            held = "motor_inertia + table_inertia" if self.kind == "rigid" else "motor_inertia"
            fix = self._substeps_hint(omega, MAX_BEARING_OMEGA_H)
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


@documented
@dataclass(frozen=True)
class SensorParams:
    """What the drive measures.

    {fields}

    Resolution = lead_mm / encoder_counts_per_rev ≈ 0.305 µm by default.  With
    ``feedback="table"`` the controllers close the loop on the table position (through the
    backlash), quantized to ``scale_resolution_mm``.
    """

    encoder_counts_per_rev: int = param(65536, "16-bit motor encoder", low=1, high=2**31, range_text="[1, 2^31]")
    lead_mm: float = param(20.0, "ball-screw lead", "mm", low=0, high=1000, low_open=True)
    quantize: bool = param(True, "round the motor position to encoder counts")
    velocity_filter_s: float = param(0.0, "first-order filter on the difference velocity", "s", low=0, high=1)
    delay_steps: int = param(0, "computation delay in control periods", low=0, high=1, range_text="0 or 1")
    noise_std_mm: float = param(0.0, "Gaussian position noise before quantization", "mm", low=0, high=1)
    feedback: str = param(
        "motor", '"motor": rotary encoder on the motor (the paper\'s); "table": a linear scale on the table',
        kind="choice", choices=FEEDBACK_SENSORS, range_text=" ",
    )  # fmt: skip
    scale_resolution_mm: float = param(
        1e-4, 'linear-scale resolution (feedback="table")', "mm", low=0, high=0.1, low_open=True
    )

    def __post_init__(self) -> None:
        validate_fields(self)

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
