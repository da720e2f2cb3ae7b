"""The registry of friction models (name → params class) and :func:`make_friction`."""

from __future__ import annotations

import dataclasses
from typing import Any

from .base import FrictionParams
from .coulomb import CoulombParams
from .dahl import DahlParams
from .gms import GMSParams
from .lugre import LuGreParams
from .none import NoFrictionParams
from .twosep import TwoSEPParams

FRICTION_MODELS: dict[str, type[FrictionParams]] = {
    cls.name: cls for cls in (TwoSEPParams, LuGreParams, DahlParams, GMSParams, CoulombParams, NoFrictionParams)
}


def make_friction(spec: str | FrictionParams | dict[str, Any] | None = "2sep") -> FrictionParams:
    """Friction parameters from a model name, a params object or ``{"model": name, **fields}``.

    Unknown names raise ValueError listing the known ones; unknown fields raise ValueError.
    """
    if spec is None:
        return NoFrictionParams()
    if isinstance(spec, FrictionParams):
        known_ids = {cls.model_id: cls.name for cls in FRICTION_MODELS.values()}
        if spec.model_id not in known_ids:  # the kernels would fall through to no friction
            raise ValueError(
                f"friction {type(spec).__name__} has model_id={spec.model_id!r}, which no kernel implements; "
                f"registered: {', '.join(f'{i} ({n})' for i, n in sorted(known_ids.items()))}"
            )
        return spec
    if isinstance(spec, str):
        key = spec.lower()
        if key not in FRICTION_MODELS:
            raise ValueError(f"friction={spec!r} is unknown; choose one of {', '.join(map(repr, FRICTION_MODELS))}")
        return FRICTION_MODELS[key]()
    if isinstance(spec, dict):
        fields = dict(spec)
        name = fields.pop("model", "2sep")
        if not isinstance(name, str):
            raise ValueError(
                f"friction['model']={name!r} must be a model name, one of {', '.join(map(repr, FRICTION_MODELS))}"
            )
        cls = FRICTION_MODELS[name.lower()] if name.lower() in FRICTION_MODELS else type(make_friction(name))
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = set(fields) - known
        if unknown:
            raise ValueError(f"friction fields {sorted(unknown)} unknown for {name!r}; known: {sorted(known)}")
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
        return cls(**fields)
    raise ValueError(f"friction must be a model name, a FrictionParams or a dict, got {type(spec).__name__}")
