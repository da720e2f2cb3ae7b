"""Domain randomization: per-episode draws of friction, inertia, backlash, noise and model.

A spec is a dict (or preset name "mild" / "wide") with optional keys::

    friction_scale: (lo, hi)      multiplies force levels and presliding stiffness
    inertia_scale:  (lo, hi)      multiplies both inertias
    backlash_mm:    (lo, hi)
    noise_std_mm:   (lo, hi)
    friction_map:   (lo, hi)      friction varying along the stroke, amplitude drawn in the range
    delay_probability: p          one control period of computation delay with probability p
    models:         ["2sep", "gms", ...]   friction model drawn uniformly

All draws come from the env's ``np_random``; the values are in ``env.unwrapped.episode.params_info``
and ``reset(options={"params": env.unwrapped.episode.params_info})`` replays them exactly.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..friction import FrictionParams, make_friction
from ..friction_map import FrictionMap
from ..params import AxisParams, SensorParams

PRESETS: dict[str, dict[str, Any]] = {
    "mild": {"friction_scale": (0.8, 1.2), "inertia_scale": (0.9, 1.1), "backlash_mm": (0.015, 0.025)},
    "wide": {
        "friction_scale": (0.6, 1.5),
        "inertia_scale": (0.8, 1.2),
        "backlash_mm": (0.0, 0.04),
        "noise_std_mm": (0.0, 3e-4),
        "models": ["2sep", "gms", "lugre"],
    },
}
PAIR_KEYS = ("friction_scale", "inertia_scale", "backlash_mm", "noise_std_mm", "friction_map")
KEYS = (*PAIR_KEYS, "delay_probability", "models")


class Randomizer:
    """Draws per-episode plants from a spec; the whole spec is checked when it is built."""

    def __init__(
        self, spec: dict[str, Any] | None, friction: FrictionParams | None = None, axis: AxisParams | None = None
    ) -> None:
        self.spec = dict(spec or {})
        self.base_friction = friction or make_friction("2sep")
        self.base_axis = axis or AxisParams()
        unknown = set(self.spec) - set(KEYS)
        if unknown:
            raise ValueError(f"randomize keys {sorted(unknown)} unknown; known: {list(KEYS)}")
        if "delay_probability" in self.spec:
            q = self.spec["delay_probability"]
            if isinstance(q, bool) or not isinstance(q, (int, float)) or not 0.0 <= float(q) <= 1.0:
                raise ValueError(f"randomize['delay_probability']={q!r} must be a number in [0, 1]")
            self.spec["delay_probability"] = float(q)
        for k in PAIR_KEYS:
            if k in self.spec:
                try:
                    lo, hi = (float(x) for x in self.spec[k])
                except (TypeError, ValueError):
                    raise ValueError(f"randomize[{k!r}]={self.spec[k]!r} must be a pair (lo, hi)") from None
                if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
                    raise ValueError(f"randomize[{k!r}]=({lo}, {hi}) must be finite with 0 <= lo <= hi")
                self.spec[k] = (lo, hi)
        if "models" in self.spec:
            models = self.spec["models"]
            if isinstance(models, (str, dict)) or not isinstance(models, (list, tuple)) or not models:
                raise ValueError(f"randomize['models']={models!r} must be a non-empty list of friction models")
            self.models = [make_friction(m) for m in models]
        self._check_extremes()

    def _check_extremes(self) -> None:
        """Build the plant at both ends of every range, for every model: a draw can never fail."""
        sp = self.spec
        ends = {k: sp.get(k, (None, None)) for k in PAIR_KEYS}
        models = getattr(self, "models", [self.base_friction])
        base = self.base_axis
        for k, (lo, hi) in ends.items():
            for value in (lo, hi):
                if value is None:
                    continue
                try:
                    if k == "friction_scale":
                        for m in models:
                            m.scaled(force_scale=value, stiffness_scale=value)
                    elif k == "inertia_scale":
                        replace(
                            base, motor_inertia=base.motor_inertia * value, table_inertia=base.table_inertia * value
                        )
                    elif k == "backlash_mm":
                        replace(base, backlash_mm=value)
                    elif k == "noise_std_mm":
                        SensorParams(noise_std_mm=value)
                    elif k == "friction_map":
                        FrictionMap.random(np.random.default_rng(0), value)
                except ValueError as exc:
                    raise ValueError(f"randomize[{k!r}] end {value:g} gives an invalid plant: {exc}") from None

    def draw(
        self, rng: np.random.Generator, axis: AxisParams, friction: FrictionParams, sensors: SensorParams, fixed: Any
    ) -> tuple[AxisParams, FrictionParams, SensorParams, dict[str, Any]]:
        if fixed is not None:
            axis, friction, sensors = plant_from_info(fixed)
        elif self.spec:
            sp = self.spec

            def u(key: str, default: float) -> float:
                return float(rng.uniform(*sp[key])) if key in sp else default

            if "models" in sp:
                friction = self.models[int(rng.choice(len(self.models)))]
            fs = u("friction_scale", 1.0)
            friction = friction.scaled(force_scale=fs, stiffness_scale=fs)
            ms = u("inertia_scale", 1.0)
            axis = replace(
                axis,
                motor_inertia=axis.motor_inertia * ms,
                table_inertia=axis.table_inertia * ms,
                backlash_mm=u("backlash_mm", axis.backlash_mm),
            )
            sensors = replace(sensors, noise_std_mm=u("noise_std_mm", sensors.noise_std_mm))
            if "friction_map" in sp:  # friction varying along the stroke, up to the drawn amplitude
                axis = replace(axis, friction_map=FrictionMap.random(rng, u("friction_map", 0.0)))
            if "delay_probability" in sp:  # drawn last: the other draws stay as they were without it
                sensors = replace(sensors, delay_steps=int(rng.random() < sp["delay_probability"]))
        info = {"axis": axis.to_dict(), "friction": friction.to_dict(), "sensors": sensors.to_dict()}
        return axis, friction, sensors, info


def plant_from_info(fixed: Any) -> tuple[AxisParams, FrictionParams, SensorParams]:
    """The plant of ``episode.params_info`` (reset option ``params``), with errors that name it."""
    if not isinstance(fixed, dict) or set(fixed) != {"axis", "friction", "sensors"}:
        got = sorted(fixed) if isinstance(fixed, dict) else type(fixed).__name__
        raise ValueError(
            f"reset options: params must be a dict with keys axis, friction, sensors "
            f"(as in env.unwrapped.episode.params_info), got {got}"
        )
    for key in ("axis", "sensors"):
        if not isinstance(fixed[key], dict):
            raise ValueError(f"reset options: params[{key!r}] must be a dict of field values")
    try:
        return AxisParams(**fixed["axis"]), make_friction(fixed["friction"]), SensorParams(**fixed["sensors"])
    except TypeError as exc:
        raise ValueError(f"reset options: params: {exc}") from None


def make_randomizer(
    spec: str | dict[str, Any] | None, friction: FrictionParams | None = None, axis: AxisParams | None = None
) -> Randomizer:
    """A randomizer of ``spec`` around the env's ``friction`` and ``axis`` (checked at both range ends)."""
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"randomize={spec!r} is unknown; choose one of {list(PRESETS)} or pass a dict")
        return Randomizer(PRESETS[spec], friction, axis)
    if spec is not None and not isinstance(spec, dict):
        raise ValueError(f"randomize must be None, a preset name or a dict, got {type(spec).__name__}")
    return Randomizer(spec, friction, axis)
