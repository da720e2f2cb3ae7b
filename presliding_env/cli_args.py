"""Argument parsers shared by the ``baselines`` and ``agents`` command lines."""

from __future__ import annotations

import argparse
from collections.abc import Callable, Sequence


def parse_seeds(text: str) -> list[int]:
    """'0-4' → [0..4]; '1,3,7' → [1, 3, 7]."""
    try:
        if "-" in text:
            a, b = text.split("-", 1)
            seeds = list(range(int(a), int(b) + 1))
        else:
            seeds = [int(x) for x in text.split(",")]
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: use a range like 0-4 or a list like 0,2,5") from None
    if not seeds or min(seeds) < 0:
        raise argparse.ArgumentTypeError(f"{text!r}: need at least one seed ≥ 0")
    return seeds


def name_list(choices: Sequence[str], what: str) -> Callable[[str], list[str]]:
    """Parser of a comma list whose items must be among ``choices``."""

    def parse(text: str) -> list[str]:
        names = [c.strip() for c in text.split(",") if c.strip()]
        bad = [c for c in names if c not in choices]
        if bad or not names:
            raise argparse.ArgumentTypeError(f"unknown {what} {bad}; choose from {','.join(choices)}")
        return names

    return parse
