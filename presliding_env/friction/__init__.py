"""Friction models, one module each, selectable by name ("2sep" is the default)."""

from __future__ import annotations

from .base import FrictionParams
from .coulomb import CoulombParams
from .dahl import DahlParams
from .gms import GMSParams
from .loops import hysteresis
from .lugre import LuGreParams
from .none import NoFrictionParams
from .registry import FRICTION_MODELS, make_friction
from .twosep import TwoSEPParams

__all__ = [
    "FRICTION_MODELS",
    "CoulombParams",
    "DahlParams",
    "FrictionParams",
    "GMSParams",
    "LuGreParams",
    "NoFrictionParams",
    "TwoSEPParams",
    "hysteresis",
    "make_friction",
]
