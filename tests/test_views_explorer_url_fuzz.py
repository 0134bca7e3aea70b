"""Fuzz of the explorer's URL parser (issue 27, the explorer keeps its state): every query
gives a page state, or the current state and a message naming what is wrong; never an
exception, and a state it gives round-trips through its own URL."""

from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from jaxsusp.model.car import FIELDS
from jaxsusp.views.explorer import PageState, parse_state, state_query

NAMES = ["mode", "eps1", "eps2", "eps3", "eps4", "V_20", "C", "road", "speed", "spring"]
NAMES += ["spring_name", *FIELDS, "x"]
VALUES = (
    st.sampled_from(["physical", "dimensionless", "custom", "linear", "B", "h", "", "nan"])
    | st.floats(allow_nan=True, allow_infinity=True).map(repr)
    | st.floats(1e-9, 1e6).map(repr)
    | st.text(max_size=6)
)
ARBITRARY = st.dictionaries(
    st.sampled_from(NAMES), VALUES | st.lists(VALUES, min_size=1, max_size=2), max_size=5
)
VALID = [
    {"mode": "physical", "m_s": "400.0", "k_t": "150000.0", "V_20": "0.0105", "C": "1.5e-08"},
    {"mode": "physical", "road": "C", "speed": "25.0", "h_0": "0.17", "A_0": "0.018"},
    {"eps1": "0.16", "eps2": "2.5", "eps3": "0.25", "eps4": "0.7", "m_u": "45.0"},
]


@st.composite
def near_valid(draw):
    """A valid query with one entry changed or added."""
    q = dict(draw(st.sampled_from(VALID)))
    q[draw(st.sampled_from(NAMES))] = draw(VALUES | st.floats(1e-9, 1e6).map(repr))
    return q


QUERIES = ARBITRARY | near_valid()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(QUERIES)
@example({**VALID[0], "alpha": "1.0"})  # an area slope that leaves the spring no stiffness
def test_every_query_gives_a_state_or_a_message(query):
    state, message = parse_state(query)
    assert isinstance(state, PageState)
    if message is not None:
        assert state == parse_state({})[0] and isinstance(message, str) and message
        return
    again, message = parse_state(state_query(state))
    assert message is None and again.mode == state.mode, (state, message)
    assert (again.car, again.road, again.speed) == (state.car, state.road, state.speed)
    assert again.spring == state.spring
    for k in ("eps1", "eps2", "eps3", "eps4"):
        assert float(getattr(again.design, k)) == float(getattr(state.design, k)), k
    if state.mode == "physical":  # the dimensionless mode's hardware follows its design
        assert (again.V_20, again.C) == (state.V_20, state.C)


def test_a_misspelt_parameter_is_named_not_ignored():
    state, message = parse_state({"mode": "physical", "m_ss": "400.0"})
    assert state == parse_state({})[0]
    assert message.startswith("m_ss in the URL is not a parameter of the page"), message
    assert "m_s" in message and "V_20" in message
