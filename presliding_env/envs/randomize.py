"""Domain randomization: per-episode draws of friction, inertia, backlash, noise and model.

A spec is a dict (or preset name "mild" / "wide") with optional keys::

    friction_scale: (lo, hi)      multiplies force levels and presliding stiffness
    inertia_scale:  (lo, hi)      multiplies both inertias
    backlash_mm:    (lo, hi)
    noise_std_mm:   (lo, hi)
    models:         ["2sep", "gms", ...]   friction model drawn uniformly

All draws come from the env's ``np_random``; the values are reported in ``info["params"]``
and ``reset(options={"params": info["params"]})`` replays them exactly.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import numpy as np

from ..friction import FrictionParams, make_friction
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
KEYS = ("friction_scale", "inertia_scale", "backlash_mm", "noise_std_mm", "models")


class Randomizer:
    def __init__(self, spec: dict[str, Any] | None) -> None:
        self.spec = dict(spec or {})
        unknown = set(self.spec) - set(KEYS)
        if unknown:
            raise ValueError(f"randomize keys {sorted(unknown)} unknown; known: {list(KEYS)}")
        for k in KEYS[:-1]:
            if k in self.spec:
                lo, hi = (float(x) for x in self.spec[k])
                if not (np.isfinite(lo) and np.isfinite(hi) and 0 <= lo <= hi):
                    raise ValueError(f"randomize[{k!r}]=({lo}, {hi}) must be finite with 0 <= lo <= hi")
        for m in self.spec.get("models", []):
            make_friction(m)

    def draw(
        self, rng: np.random.Generator, axis: AxisParams, friction: FrictionParams, sensors: SensorParams, fixed: Any
    ) -> tuple[AxisParams, FrictionParams, SensorParams, dict[str, Any]]:
        if fixed is not None:
            f = dict(fixed)
            axis = AxisParams(**f["axis"])
            friction = make_friction(f["friction"])
            sensors = SensorParams(**f["sensors"])
        elif self.spec:
            sp = self.spec

            def u(key: str, default: float) -> float:
                return float(rng.uniform(*sp[key])) if key in sp else default

            if "models" in sp:
                friction = make_friction(str(rng.choice(sp["models"])))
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
        info = {"axis": axis.to_dict(), "friction": friction.to_dict(), "sensors": sensors.to_dict()}
        return axis, friction, sensors, info


def make_randomizer(spec: str | dict[str, Any] | None) -> Randomizer:
    if isinstance(spec, str):
        if spec not in PRESETS:
            raise ValueError(f"randomize={spec!r} is unknown; choose one of {list(PRESETS)} or pass a dict")
        return Randomizer(PRESETS[spec])
    if spec is not None and not isinstance(spec, dict):
        raise ValueError(f"randomize must be None, a preset name or a dict, got {type(spec).__name__}")
    return Randomizer(spec)
