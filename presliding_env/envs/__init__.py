"""Gymnasium environments (registered on ``import presliding_env``)."""

from .axis_env import OBS_NAMES, PRIVILEGED_NAMES, PreslidingAxisEnv

__all__ = ["OBS_NAMES", "PRIVILEGED_NAMES", "PreslidingAxisEnv"]
