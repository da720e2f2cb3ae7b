"""Named slots of a flat float64 array, declared once, block by block.

The numba kernels index flat arrays by module-level integers (numba freezes them as
compile-time constants).  A :class:`Layout` hands those integers out in declaration order, so
no offset is ever written by hand: ``layout.py`` declares each component's block, and each
slot may name the attribute of the component's parameter object that fills it, from which
:func:`pack_block` packs the object.  Friction models declare their own sub-blocks with
:func:`sub_slots`.
"""

from __future__ import annotations

from collections.abc import Sequence
from operator import attrgetter
from typing import Any

import numpy as np

SlotSpec = str | tuple[str, str]


class Layout:
    """An append-only map ``slot name -> index`` grouped into named blocks."""

    def __init__(self, name: str) -> None:
        self.name = name
        self.size = 0
        self.slots: dict[str, int] = {}
        self.blocks: dict[str, range] = {}
        self.sources: dict[str, tuple[tuple[int, str], ...]] = {}

    def block(self, block: str, *slots: SlotSpec) -> tuple[int, ...]:
        """Append one slot per spec (``"NAME"`` or ``("NAME", "source_attribute")``); returns the indices."""
        start = self.size
        out, sources = [], []
        for spec in slots:
            name, source = (spec, None) if isinstance(spec, str) else spec
            if name in self.slots:
                raise ValueError(f"{self.name} layout: slot {name!r} declared twice")
            self.slots[name] = self.size
            out.append(self.size)
            if source is not None:
                sources.append((self.size, source))
            self.size += 1
        self._close(block, start, tuple(sources))
        return tuple(out)

    def run(self, block: str, name: str, length: int) -> int:
        """Append ``length`` slots owned by one component (its own sub-layout); returns the first index."""
        start = self.size
        self.slots[name] = start
        self.size += length
        self._close(block, start, ())
        return start

    def _close(self, block: str, start: int, sources: tuple[tuple[int, str], ...]) -> None:
        if block in self.blocks:
            raise ValueError(f"{self.name} layout: block {block!r} declared twice")
        self.blocks[block] = range(start, self.size)
        self.sources[block] = sources

    def end(self, block: str) -> int:
        """One past the last index of ``block``."""
        return self.blocks[block].stop


def pack_block(layout: Layout, block: str, obj: Any, out: np.ndarray) -> None:
    """Write ``float(obj.<source>)`` into every slot of ``block`` that names a source (dotted paths allowed)."""
    for index, source in layout.sources[block]:
        out[index] = float(attrgetter(source)(obj))


def sub_slots(base: int, fields: Sequence[tuple[str, int]]) -> dict[str, int]:
    """Absolute indices of consecutive fields ``(name, width)`` starting at ``base``."""
    out: dict[str, int] = {}
    i = base
    for name, width in fields:
        out[name] = i
        i += width
    return out
