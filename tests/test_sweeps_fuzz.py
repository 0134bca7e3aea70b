"""Fuzz of the spec parser, the car parser and the datasheet readers (issue 27).

Every input either gives a result or raises ValueError or TypeError with a message;
never another exception, and no file is left behind (the parsers only read).
"""

import copy
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jaxsusp.model import AirSpring, parse_car
from jaxsusp.sweeps import SweepSpec, load_spec, parse_spec

NAMES = [
    "axes", "fixed", "options", "car", "eps1", "eps2", "eps3", "eps4", "C", "b", "V_20",
    "amplitude", "frequency", "R_F", "m_s", "model", "r_range", "tol", "max_periods",
    "levelled", "geomspace", "linspace", "values", "spring_table", "datasheet", "A_0", "h_0",
    "m_u", "k_t", "alpha", "v", "V_10", "n", "height", "area", "volume", "forces",
    "gauge_pressures",
]  # fmt: skip
SCALARS = (
    st.none()
    | st.booleans()
    | st.integers(-3, 300)
    | st.floats(allow_nan=True, allow_infinity=True)
    | st.sampled_from(["linear", "nonlinear", "linear_si", "", "x.csv", "x.npz"])
    | st.text(max_size=6)
)
KEYS = st.sampled_from(NAMES) | st.text(max_size=5)
VALUES = st.recursive(
    SCALARS,
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(KEYS, inner, max_size=4),
    max_leaves=16,
)
VALID = [
    {"axes": {"eps4": {"geomspace": [0.1, 10.0, 5]}}, "fixed": {"eps1": 0.15, "eps2": 3.0, "eps3": 0.2}},
    {
        "axes": {"frequency": [1.0, 2.0]},
        "fixed": {"C": 5e-9, "amplitude": 0.01},
        "options": {"model": "nonlinear", "tol": 1e-3},
        "car": {"m_s": 300.0},
    },
    {"axes": {"V_20": {"linspace": [0.006, 0.02, 3]}}, "fixed": {"R_F": 8e6}, "options": {"levelled": False}},
]  # fmt: skip
OK = (ValueError, TypeError)
FOLDER = Path(tempfile.mkdtemp(prefix="jaxsusp-fuzz-"))
FUZZ = settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def _paths(tree, prefix=()):
    """Every (path, value) of a nested mapping/list."""
    yield prefix, tree
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _paths(v, (*prefix, k))
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _paths(v, (*prefix, i))


@st.composite
def near_valid(draw):
    """A valid spec with one entry replaced (or added) by an arbitrary value."""
    spec = copy.deepcopy(draw(st.sampled_from(VALID)))
    paths = [p for p, _ in _paths(spec) if p]
    path = draw(st.sampled_from(paths))
    node = spec
    for k in path[:-1]:
        node = node[k]
    if draw(st.booleans()):
        node[path[-1]] = draw(VALUES)
    elif isinstance(node, dict):
        node[draw(KEYS)] = draw(VALUES)
    return spec


def _outcome(fn, *args, **kwargs):
    before = sorted(os.listdir(FOLDER)), sorted(os.listdir("."))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a warning is a result, not a failure
        try:
            result = fn(*args, **kwargs)
        except OK as err:
            assert str(err), f"{type(err).__name__} without a message"
            result = None
    assert (sorted(os.listdir(FOLDER)), sorted(os.listdir("."))) == before, "a file was left"
    return result


@FUZZ
@given(st.dictionaries(st.sampled_from(["axes", "fixed", "options", "car"]) | KEYS, VALUES))
def test_parse_spec_on_arbitrary_tables(data):
    r = _outcome(parse_spec, data, base_dir=FOLDER)
    assert r is None or isinstance(r, SweepSpec)


@FUZZ
@given(near_valid())
def test_parse_spec_on_specs_one_entry_off_a_valid_one(data):
    r = _outcome(parse_spec, data, base_dir=FOLDER)
    assert r is None or isinstance(r, SweepSpec)
    if r is not None:
        assert r.size == int(np.prod(r.shape)) and len(r.digest) == 64


@FUZZ
@given(st.text(max_size=200) | st.sampled_from(["[axes]\neps4 = [1.0]\n", "[axes\n", "x = 1"]))
def test_load_spec_on_arbitrary_text(text):
    path = FOLDER / "spec.toml"
    path.write_text(text, encoding="utf-8")
    try:
        r = _outcome(load_spec, path)
    finally:
        path.unlink()
    assert r is None or isinstance(r, SweepSpec)


ARRAYS = st.lists(
    st.floats(allow_nan=True, allow_infinity=True) | st.integers(-10, 10) | st.text(max_size=2),
    max_size=8,
) | st.lists(st.lists(st.floats(-1.0, 1e6), max_size=5), max_size=4)
GOODISH = st.lists(st.floats(1e-3, 1.0), min_size=4, max_size=8).map(sorted)


@FUZZ
@given(ARRAYS | GOODISH, ARRAYS | GOODISH, ARRAYS | GOODISH)
def test_from_table_on_arbitrary_columns(h, a, v):
    _outcome(AirSpring.from_table, h, a, v)


@FUZZ
@given(ARRAYS | GOODISH, ARRAYS | GOODISH, ARRAYS | st.lists(GOODISH, max_size=3), ARRAYS | GOODISH)
def test_from_datasheet_on_arbitrary_columns(h, p, f, v):
    _outcome(AirSpring.from_datasheet, h, p, f, v)


@FUZZ
@given(
    st.sampled_from(["spring_table", "datasheet"]),
    st.sampled_from([".csv", ".npz", ".txt"]),
    st.binary(max_size=300)
    | st.text(max_size=300).map(str.encode)
    | st.sampled_from([b"height,area,volume\n0.1,0.01,0.001\n", b"height,volume,F@3 bar\n1,2,3\n"]),
)
def test_spring_files_of_arbitrary_bytes(kind, suffix, content):
    path = FOLDER / f"spring{suffix}"
    path.write_bytes(content)
    try:
        _outcome(parse_car, {kind: path.name}, base_dir=FOLDER)
    finally:
        path.unlink()
