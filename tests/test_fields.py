"""Field metadata declared once: the validation and the docstring tables come from it."""

import dataclasses
import math
import re
from pathlib import Path

import pytest

import presliding_env as pe
from presliding_env import fields
from presliding_env.friction_map import FrictionMap
from presliding_env.ilc import ILC

DOCUMENTED = [pe.AxisParams, pe.SensorParams, pe.Controller, ILC, FrictionMap, *pe.FRICTION_MODELS.values()]
DOCUMENTED = [c for c in DOCUMENTED if fields.declared_fields(c)]  # NoFrictionParams has none


@pytest.mark.parametrize("cls", DOCUMENTED, ids=lambda c: c.__name__)
def test_the_docstring_table_is_the_generated_one(cls):
    assert fields.field_table(cls, "    ") in cls.__doc__
    names = [row[0] for row in fields.field_rows(cls)]
    assert names == [f.name for f in dataclasses.fields(cls)]  # every field has its metadata


def _probes(cls):
    for f, spec in fields.declared_fields(cls):
        if spec.kind not in ("float", "int") or spec.low_field:
            continue
        for bound, is_open, side in ((spec.low, spec.low_open, -1), (spec.high, spec.high_open, 1)):
            if math.isinf(bound):
                continue
            step = max(1.0, abs(bound)) * 1e-6 if spec.kind == "float" else 1
            yield f.name, bound if is_open else bound + side * step


@pytest.mark.parametrize("cls", DOCUMENTED, ids=lambda c: c.__name__)
def test_every_declared_range_is_enforced(cls):
    """A value just outside a declared range raises ValueError naming the class and field:
    no class declares a range it does not check."""
    cls()  # the defaults are valid
    probes = list(_probes(cls))
    for name, value in probes:
        with pytest.raises(ValueError, match=rf"{cls.__name__}\.{name}"):
            cls(**{name: value})
    for f, spec in fields.declared_fields(cls):
        if spec.kind == "bool":
            with pytest.raises(ValueError, match=rf"{cls.__name__}\.{f.name} must be True or False"):
                cls(**{f.name: "no"})
        if spec.kind == "choice":
            with pytest.raises(ValueError, match=rf"{cls.__name__}\.{f.name}='bogus' is unknown"):
                cls(**{f.name: "bogus"})


@pytest.mark.parametrize("cls", DOCUMENTED, ids=lambda c: c.__name__)
def test_a_subnormal_value_is_refused_by_every_float_field(cls):
    """0 < |value| < 2.2e-308 is an error wherever 0 is allowed or the range is open at 0: its
    reciprocal overflows (a subnormal LuGre sigma0 or Coulomb v_eps made NaN trajectories)."""
    for f, spec in fields.declared_fields(cls):
        if spec.kind != "float" or spec.low_field or not (spec.low <= 0.0 <= spec.high):
            continue
        with pytest.raises(ValueError, match=rf"{cls.__name__}\.{f.name}=5e-324 is subnormal"):
            cls(**{f.name: 5e-324})


def test_a_bound_from_another_field_is_enforced():
    with pytest.raises(
        ValueError, match=r"fs_nm=0.04 is out of range; allowed range \[0.05, 1.9\] Nm \(fs_nm >= fc_nm\)"
    ):
        pe.TwoSEPParams(fs_nm=0.04)
    with pytest.raises(ValueError, match=r"AxisParams.stroke_max_mm=0 is out of range; allowed range \(0, 10000\]"):
        pe.AxisParams(stroke_max_mm=0.0)


def test_range_and_number_formatting():
    spec = fields.Spec(doc="x", low=0.0, high=1e5, low_open=True)
    assert fields.range_text(spec) == "(0, 1e5]"
    assert [fields._number(x) for x in (3e-4, 1.5e-5, 0.02, 1480.0, 1e6)] == ["3e-4", "1.5e-5", "0.02", "1480", "1e6"]


def test_no_hand_written_field_table_is_left_in_the_package():
    header = re.compile(r"^\s*field\s+unit\s+default\s+meaning", re.M)
    package = Path(pe.__file__).parent
    offenders = [str(p.relative_to(package)) for p in package.rglob("*.py") if header.search(p.read_text())]
    assert offenders == []
