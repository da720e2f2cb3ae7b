"""presliding-env: a numba simulator of a ball-screw servo axis with presliding friction,
the paper's reference controllers (P-PI, PI-PI, P-PI-FFFO) and gymnasium environments."""

from __future__ import annotations

from .control import PIPI, PPI, PPIFFFO, Controller, NoController, make_controller
from .friction import (
    FRICTION_MODELS,
    CoulombParams,
    DahlParams,
    FrictionParams,
    GMSParams,
    LuGreParams,
    NoFrictionParams,
    TwoSEPParams,
    make_friction,
)
from .params import AxisParams, SensorParams
from .references import Reference, paper_profile, random_moves, settling_move
from .simulate import Trajectory, simulate, simulate_batch

__version__ = "0.1.0"

__all__ = [
    "FRICTION_MODELS",
    "PIPI",
    "PPI",
    "PPIFFFO",
    "AxisParams",
    "Controller",
    "CoulombParams",
    "DahlParams",
    "FrictionParams",
    "GMSParams",
    "LuGreParams",
    "NoController",
    "NoFrictionParams",
    "Reference",
    "SensorParams",
    "Trajectory",
    "TwoSEPParams",
    "make_controller",
    "make_friction",
    "paper_profile",
    "random_moves",
    "settling_move",
    "simulate",
    "simulate_batch",
]
