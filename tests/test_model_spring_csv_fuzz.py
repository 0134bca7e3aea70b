"""Fuzz of the one CSV reader of springs (`jaxsusp.model.spring_from_csv`, which the explorer's
upload and a spec's ``spring_table``/``datasheet`` file share), issue 27: every input gives a
spring or raises ValueError/TypeError with a message, never another exception, and writes
no file. Inputs: arbitrary bytes and text, and CSV tables of plausible headers over rows of
arbitrary numbers (which reach the fits and their unit-slip checks)."""

import os
import warnings

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jaxsusp.model import AirSpring, spring_from_csv

HEADS = [
    "height", "height [m]", "area", "area [m^2]", "volume", "volume (m3)", "F@3 bar",
    "F@300 kPa", "F@0.5 MPa", "F at 2e5 Pa", "400000", "F@3 psi", "F@", "force@x", "",
    " ", "h", "F@-1 bar", "F@1e400",
]  # fmt: skip
NUMBER = st.floats(allow_nan=True, allow_infinity=True) | st.floats(1e-4, 1e6)
CELL = NUMBER.map(repr) | st.sampled_from(["", "nan", "x", "1,2", '"3"', " 0.1 "])
FUZZ = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@st.composite
def tables(draw):
    heads = draw(st.lists(st.sampled_from(HEADS), min_size=1, max_size=6))
    n = draw(st.integers(0, 8))
    if draw(st.booleans()):  # rows of numbers, one per head (most reach the readers)
        rows = [[repr(draw(NUMBER)) for _ in heads] for _ in range(n)]
    else:
        rows = [draw(st.lists(CELL, max_size=len(heads) + 1)) for _ in range(n)]
    text = ",".join(heads) + "\n" + "\n".join(",".join(r) for r in rows)
    return text.encode() if draw(st.booleans()) else text


H = np.linspace(0.12, 0.21, 8)
AREA = 0.0167 - 0.11 * (H - 0.165)
VOLUME = 0.0029 + 0.0169 * (H - 0.165)
P = np.array([2e5, 4e5, 6e5])


@st.composite
def near_valid(draw):
    """A valid spring table or datasheet with one column scaled (a unit slip), replaced by
    arbitrary numbers, or with one cell changed: these reach the fits and their checks."""
    if draw(st.booleans()):
        heads, cols = ["height", "area", "volume"], [H, AREA, VOLUME]
    else:
        heads = ["height", "volume", *(f"F@{p / 1e5:g} bar" for p in P)]
        cols = [H, VOLUME, *(p * AREA for p in P)]
    cols = [np.array(c, dtype=float) for c in cols]
    j = draw(st.integers(0, len(cols) - 1))
    how = draw(st.sampled_from(["scale", "replace", "cell"]))
    if how == "scale":
        cols[j] = cols[j] * draw(st.sampled_from([1e-3, 1e-2, 0.5, 1.0, 1e2, 1e3, -1.0, 0.0]))
    elif how == "replace":
        cols[j] = np.array(draw(st.lists(NUMBER, min_size=len(H), max_size=len(H))))
    else:
        cols[j][draw(st.integers(0, len(H) - 1))] = draw(NUMBER)
    rows = "\n".join(",".join(repr(float(c[i])) for c in cols) for i in range(len(H)))
    return ",".join(heads) + "\n" + rows + "\n"


def _outcome(data):
    before = sorted(os.listdir("."))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # a warning is a result, not a failure
        try:
            kind, spring = spring_from_csv(data, "f.csv")
        except (ValueError, TypeError) as err:
            assert str(err), f"{type(err).__name__} without a message"
        else:
            assert kind in ("spring_table", "datasheet") and isinstance(spring, AirSpring)
            assert np.all(np.isfinite(np.asarray(spring.height)))
    assert sorted(os.listdir(".")) == before, "a file was left"


@FUZZ
@given(tables())
def test_spring_csv_tables_of_arbitrary_numbers(data):
    _outcome(data)


@FUZZ
@given(st.binary(max_size=300) | st.text(max_size=300) | st.sampled_from([None, 3, [b"x"]]))
def test_spring_csv_of_arbitrary_bytes_text_or_objects(data):
    _outcome(data)


@FUZZ
@given(near_valid())
def test_spring_csv_near_a_valid_one(data):
    _outcome(data)
