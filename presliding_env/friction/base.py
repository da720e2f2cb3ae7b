"""Common base of the friction parameter dataclasses."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, ClassVar

import numpy as np

# Slots of the per-model friction state shared by every model (see layout.FT0).
ST_FORCE = 0  # friction force after the last update [Nm]
ST_VEL = 1  # velocity of the last update [mm/s]


@dataclass(frozen=True)
class FrictionParams:
    """Base class: a frozen, self-validating record that packs into a float64 block.

    Subclasses set ``name`` (the string users select the model by) and ``model_id``
    (the integer the kernels dispatch on), validate in ``__post_init__`` and
    implement :meth:`_values` (the floats stored after the model id).
    """

    name: ClassVar[str] = ""
    model_id: ClassVar[int] = -1

    def _values(self) -> list[float]:
        raise NotImplementedError

    def pack(self) -> np.ndarray:
        """Parameter block for the kernels: ``[model_id, *values]`` as float64."""
        return np.array([float(self.model_id), *self._values()], dtype=np.float64)

    def to_dict(self) -> dict[str, Any]:
        """JSON-serializable form: ``{"model": name, **fields}``."""
        d = {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}
        return {"model": self.name, **d}

    def scaled(self, force_scale: float = 1.0, stiffness_scale: float = 1.0) -> FrictionParams:
        """Copy with force levels and presliding stiffness multiplied (domain randomization).

        Models override this to scale their own fields; the default returns ``self``.
        """
        return self

    @property
    def coulomb_nm(self) -> float:
        """Coulomb (sliding) friction level [Nm]; 0 for models without one."""
        return 0.0

    def _check_stribeck_fields(self) -> None:
        """Validate the Stribeck fields fc_nm, fs_nm, vs_mm_s, delta shared by several models."""
        from .._validate import check_range

        o = type(self).__name__
        s = object.__setattr__
        s(self, "fc_nm", check_range(o, "fc_nm", self.fc_nm, 0.0, 1.9, low_open=True, unit="Nm"))  # type: ignore[attr-defined]
        s(self, "fs_nm", check_range(o, "fs_nm", self.fs_nm, self.fc_nm, 1.9, unit="Nm (fs_nm >= fc_nm)"))  # type: ignore[attr-defined]
        s(self, "vs_mm_s", check_range(o, "vs_mm_s", self.vs_mm_s, 0.0, 1e4, low_open=True, unit="mm/s"))  # type: ignore[attr-defined]
        s(self, "delta", check_range(o, "delta", self.delta, 0.5, 2.0))  # type: ignore[attr-defined]
