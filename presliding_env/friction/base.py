"""Common base of the friction models: the parameter dataclass, the layout of its slots and
the continuous-time form the reference solver integrates.

Each model declares, once, the fields it packs for the kernels (``packed``: name and width,
in order) and the state slots it keeps (``state_fields``).  :func:`param_slots` and
:func:`state_slots` turn those declarations into the absolute indices the model's kernels,
the reference solver and the tests use; :meth:`FrictionParams.pack` writes the block from
the same declaration.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields, replace
from typing import Any, ClassVar

import numpy as np

from ..fields import param, validate_fields
from ..layout import FP0, FRICTION_PARAM_SLOTS, FRICTION_STATE_SLOTS, FT0
from ..slots import sub_slots

# Slots of the per-model friction state shared by every model (see layout.FT0).
ST_FORCE = 0  # friction force after the last update [Nm]
ST_VEL = 1  # velocity of the last update [mm/s]
SHARED_STATE_SLOTS = 2

FieldSpec = tuple[tuple[str, int], ...]


@dataclass(frozen=True)
class FrictionParams:
    """Base class: a frozen, self-validating record that packs into a float64 block.

    Subclasses set ``name`` (the string users select the model by) and ``model_id``
    (the integer the kernels dispatch on), validate in ``__post_init__``, and may set
    ``packed`` (attributes stored after the model id, with their widths; default: every
    dataclass field, width 1) and ``state_fields`` (their state slots after the shared
    force and velocity).  An attribute of width > 1 is a sequence, zero-padded.
    """

    name: ClassVar[str] = ""
    model_id: ClassVar[int] = -1
    packed: ClassVar[FieldSpec | None] = None
    state_fields: ClassVar[FieldSpec] = ()

    @classmethod
    def packed_fields(cls) -> FieldSpec:
        """The packed attributes and widths, in block order (after the model id)."""
        if cls.packed is not None:
            return cls.packed
        return tuple((f.name, 1) for f in fields(cls))  # type: ignore[arg-type]

    def pack(self) -> np.ndarray:
        """Parameter block for the kernels: ``[model_id, *packed values]`` as float64 (the id
        is a registered one: construction refuses any other)."""
        out = [float(self.model_id)]
        for attr, width in self.packed_fields():
            value = getattr(self, attr)
            if width == 1:
                out.append(float(value))
            else:
                values = [float(v) for v in value]
                out += values + [0.0] * (width - len(values))
        return np.array(out, dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serializable form: ``{"model": name, **fields}``."""
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}
        return {"model": self.name, **d}

    def replace(self, **changes: Any) -> FrictionParams:
        """Copy with some fields changed (validated again)."""
        return replace(self, **changes)

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> FrictionParams:
        """Copy with force levels and presliding stiffness multiplied (domain randomization).

        Models override this to scale their own fields; the default returns ``self``.
        """
        return self

    def __post_init__(self) -> None:
        from .registry import check_registered

        check_registered(self)  # an id with no kernels is an error here, not a frictionless run
        validate_fields(self)
        self._check()

    def _check(self) -> None:
        """Constraints between fields that their declared ranges cannot say (after those)."""

    @property
    def coulomb_nm(self) -> float:
        """Coulomb (sliding) friction level [Nm]; 0 for models without one."""
        return 0.0

    @property
    def presliding_stiffness(self) -> float:
        """Initial presliding stiffness ∂F/∂z right after a reversal [Nm/mm]; 0 for models
        without presliding (Coulomb, none)."""
        return 0.0


@dataclass(frozen=True)
class StribeckParams(FrictionParams):
    """Base of the models with a Stribeck curve S(v) = sgn(v)·[Fc + (Fs − Fc)·exp(−|v/Vs|^δ)]:
    its four fields come first, are validated here, and scale with the force level."""

    fc_nm: float = param(0.05, "Coulomb level", "Nm", low=0.0, high=1.9, low_open=True)
    fs_nm: float = param(0.065, "static (stiction) level", "Nm", low_field="fc_nm", high=1.9)
    vs_mm_s: float = param(2.0, "Stribeck velocity", "mm/s", low=0.0, high=1e4, low_open=True)
    delta: float = param(1.0, "Stribeck shape exponent", low=0.5, high=2.0)

    def _force_scaled(self, force_scale: float, **changes: Any) -> Any:
        """Copy with Fc and Fs times ``force_scale`` and ``changes`` applied."""
        return replace(self, fc_nm=self.fc_nm * force_scale, fs_nm=self.fs_nm * force_scale, **changes)

    @property
    def coulomb_nm(self) -> float:
        return self.fc_nm


def stribeck_slots(cls: type[StribeckParams]) -> tuple[int, int, int, int]:
    """Params indices of a model's Fc, Fs, Vs and δ."""
    p = param_slots(cls)
    return p["fc_nm"], p["fs_nm"], p["vs_mm_s"], p["delta"]


def param_slots(cls: type[FrictionParams]) -> dict[str, int]:
    """Absolute params indices of ``cls``'s packed attributes (first index for width > 1)."""
    spec = cls.packed_fields()
    if 1 + sum(w for _, w in spec) > FRICTION_PARAM_SLOTS:  # pragma: no cover - a model definition error
        raise ValueError(f"{cls.__name__} packs more than {FRICTION_PARAM_SLOTS} slots")
    return sub_slots(FP0 + 1, spec)


def state_slots(cls: type[FrictionParams]) -> dict[str, int]:
    """Absolute state indices of ``cls``'s own state fields (after force and velocity)."""
    if SHARED_STATE_SLOTS + sum(w for _, w in cls.state_fields) > FRICTION_STATE_SLOTS:  # pragma: no cover
        raise ValueError(f"{cls.__name__} keeps more than {FRICTION_STATE_SLOTS} state slots")
    return sub_slots(FT0 + SHARED_STATE_SLOTS, cls.state_fields)


class ContinuousForm:
    """A friction model as a continuous ODE ``ż = rhs(z, v)``, ``F = force(z, v)``, for
    :func:`presliding_env.reference_solver.reference_simulate` (one instance per contact).

    Written from the model's differential equations, not from its kernels' exact step
    updates, so the solver checks the kernels' discretization independently.  It reads the
    same packed parameter array ``p`` (the model's ``P_*`` slots).  ``d`` is the direction of
    the current smooth segment; :meth:`on_segment_start` runs at every segment boundary (a
    velocity reversal or an event of :meth:`switch_functions`) and updates memory there.
    """

    def __init__(self, p: np.ndarray) -> None:
        self.p = p
        self.d = 0.0
        self.z = np.zeros(self.n_states())

    def n_states(self) -> int:
        """Number of continuous states (0: a static law)."""
        return 0

    def force(self, z: np.ndarray, v: float) -> float:
        """Friction force [Nm] at state z and velocity v."""
        return 0.0

    def rhs(self, z: np.ndarray, v: float) -> np.ndarray:
        """dz/dt at velocity v (within the current segment)."""
        return np.zeros(0)

    def switch_functions(self, z: np.ndarray, v: float) -> list[float]:
        """Values whose zero crossing (from below) ends a smooth segment, besides a reversal."""
        return []

    def on_segment_start(self, z: np.ndarray, v_sign: float, v: float = 0.0) -> None:
        """A segment starts with motion in direction ``v_sign`` (0: at rest)."""
        self.turn(v_sign)

    def turn(self, v_sign: float) -> bool:
        """Record the segment direction; True when it reversed."""
        if v_sign != 0 and v_sign != self.d:
            self.d = v_sign
            return True
        return False


def stribeck_abs_ode(p: np.ndarray, slots: tuple[int, int, int, int], v: float) -> float:
    """|S(v)| from packed Stribeck fields with libm (the continuous forms' own, independent of
    the kernels' :mod:`~presliding_env.detmath`)."""
    fc, fs, vs, delta = (p[i] for i in slots)
    return float(fc + (fs - fc) * math.exp(-(abs(v / vs) ** delta)))
