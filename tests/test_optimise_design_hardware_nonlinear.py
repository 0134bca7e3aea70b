"""design_hardware on the nonlinear car (issue 26): verification by the SDE, several road
cases, body-frequency bounds, infeasible designs explained, and the errors of every new argument.

References that share no code with the package: SciPy quad road integrals of the linear
Table 1 car (tests/_hardware_reference.py) and numpy.linalg.eigvals of the linear car's
state matrix written here from docs/model.md §2-§4 (the air spring as a Zener element).
The planted failure: a datasheet rolling-lobe spring, 350 and 650 kg levelled loads,
45 kg unsprung, k_t = 2.5e5 N/m, class B at 25 m/s, travel 10 mm RMS and tyre load
0.38 RMS: the linear (tangent) answer breaks the tyre-load limit on the nonlinear car
by many standard errors, and the equivalent-linear design holds there.
"""

import numpy as np
import pytest
from hardware_reference import levelled_trim, road_rms
from tolerance import assert_close

import jaxsusp
from jaxsusp import QuarterCar, Status
from jaxsusp.model.spring import AirSpring
from jaxsusp.optimise.hardware_design import C_CATALOGUE, design_hardware

P_A, G, N, R_GAS, T_0 = 1e5, 9.81, 1.4, 287.05, 293.15
TABLE1 = QuarterCar.paper_table1()
LOADS = [285.0, 400.0]
BOUNDS = dict(V_20_bounds=(2e-3, 1.5e-2), C_bounds=(1e-9, 1e-7))
LINEAR = dict(model="tangent", verify=False)


def state_matrix(m_s, V_20, R):
    """A (5 x 5) of the levelled Table 1 car at orifice resistance R, states
    (z_s, v_s, z_u, v_u, y): travel x = z_s - z_u, spring force k_1 x + k_2 (x - y),
    damper of the Zener branch k_2 (x - y) = c y', c = k_2 T."""
    A_0, alpha, v, V_10, m_u, k_t = 0.01667, -0.1138, 0.01686, 0.00292, 50.0, 80000.0
    P_0 = P_A + m_s * G / A_0
    k_v1 = N * P_0 * v * A_0 / V_10
    k_v12 = N * P_0 * v * A_0 / (V_10 + V_20)
    k_a = -alpha * (P_0 - P_A)
    C_2 = V_20 / (N * R_GAS * T_0)
    T = R * C_2 * k_v12 / k_v1
    k_1, k_2 = k_a + k_v12, k_v1 - k_v12
    k = k_1 + k_2
    return np.array(
        [
            [0, 1, 0, 0, 0],
            [-k / m_s, 0, k / m_s, 0, k_2 / m_s],
            [0, 0, 0, 1, 0],
            [k / m_u, 0, -(k + k_t) / m_u, 0, -k_2 / m_u],
            [1 / T, 0, -1 / T, 0, -1 / T],
        ]
    )


def body_frequency(m_s, V_20, R):
    """Damped body-mode frequency, Hz: the complex eigenvalue of least modulus."""
    s = np.linalg.eigvals(state_matrix(m_s, V_20, R))
    s = s[s.imag > 1e-9 * np.abs(s)]
    return s[np.argmin(np.abs(s))].imag / (2 * np.pi)


def test_the_reference_state_matrix_has_the_transfer_function_poles():
    # det(s I - A) vanishes where the phasor denominator of _hardware_reference does
    m_s, V, C = 350.0, 8e-3, 2e-8
    R = (1 - 0.9526) / (1.185 * C)
    for s in np.linalg.eigvals(state_matrix(m_s, V, R)):
        h, P = levelled_trim(m_s)
        k_v1 = N * P * 0.01686 * 0.01667 / 0.00292
        k_v12 = N * P * 0.01686 * 0.01667 / (0.00292 + V)
        C_2 = V / (N * R_GAS * T_0)
        T = R * C_2 * k_v12 / k_v1
        K = 0.1138 * (P - P_A) + k_v12 * (1 + s * R * C_2) / (1 + s * T)
        det = (m_s * s**2 + K) * (50.0 * s**2 + K + 80000.0) - K**2
        scale = abs(m_s * s**2 * 50.0 * s**2) + abs(K * 80000.0)
        assert abs(det) <= 1e-8 * scale, (s, det)


# ---------------------------------------------------------------- several road cases

ROADS = [("C", 20.0), ("B", 30.0)]


@pytest.fixture(scope="module")
def two_roads():
    return design_hardware(
        TABLE1, LOADS, roads=ROADS, objective="acc_rms", travel_limit=0.014, grid=10,
        **BOUNDS, **LINEAR,
    )  # fmt: skip


def _quad(V, C, cases=ROADS):
    """(load, case, (acc, travel, tyre force)) by quad."""
    return np.array([[road_rms(m, V, C, levelled_trim(m), c, v) for c, v in cases] for m in LOADS])


def test_several_road_cases_hold_every_limit_and_minimise_the_worst_case(two_roads):
    d = two_roads
    assert d.converged and d.feasible and d.status == Status.OK, d.message
    assert d.responses.acc_rms.shape == (2, 2) and d.roads == (("C", 20.0), ("B", 30.0))
    ref = _quad(d.V_20, d.C)
    assert_close(d.responses.acc_rms, ref[..., 0], rtol=1e-7, what="acc_rms per load and case")
    assert_close(d.responses.travel_rms, ref[..., 1], rtol=1e-7, what="travel per load and case")
    assert np.all(ref[..., 1] <= 0.014 * (1 + 1e-7))
    assert_close(d.objective, ref[..., 0].max(), rtol=1e-7, what="worst case over loads, cases")
    # the active labels name load and case; the class-C road is the binding one
    assert any(a.startswith("travel_rms[") and a.endswith(", 0]") for a in d.active), d.active
    # a feasible neighbour is never better (1e-3 relative steps in log V_20, log C)
    for a in (-1, 1):
        for b in (-1, 0, 1):
            V, C = np.exp(np.log([d.V_20, d.C]) + 1e-3 * np.array([a, b]))
            if V > BOUNDS["V_20_bounds"][1] or C > BOUNDS["C_bounds"][1]:
                continue
            nb = _quad(V, C)
            if nb[..., 1].max() <= 0.014:
                assert nb[..., 0].max() >= ref[..., 0].max() * (1 - 1e-5)


def test_road_weights_give_the_product_weighted_mean():
    w, rw = np.array([3.0, 1.0]), np.array([1.0, 2.0])
    d = design_hardware(
        TABLE1, LOADS, roads=ROADS, objective="acc_rms", travel_limit=0.014, grid=10,
        weights=w, road_weights=rw, **BOUNDS, **LINEAR,
    )  # fmt: skip
    assert d.feasible, d.message
    ref = _quad(d.V_20, d.C)[..., 0]
    weight = np.outer(w, rw)
    assert_close(d.objective, np.sum(weight * ref) / weight.sum(), rtol=1e-7, what="mean")


def test_one_pair_and_one_road_case_agree():
    one = design_hardware(TABLE1, LOADS, "C", 20.0, objective="acc_rms", travel_limit=0.014,
                          grid=10, **BOUNDS, **LINEAR)  # fmt: skip
    many = design_hardware(TABLE1, LOADS, roads=[("C", 20.0)], objective="acc_rms",
                           travel_limit=0.014, grid=10, **BOUNDS, **LINEAR)  # fmt: skip
    assert_close([many.V_20, many.C], [one.V_20, one.C], rtol=1e-10, what="same design")
    assert one.responses.acc_rms.shape == (2,) and many.responses.acc_rms.shape == (2, 1)
    assert one.active == ("travel_rms[0]", "V_20 upper")
    assert many.active == ("travel_rms[0, 0]", "V_20 upper")


def test_to_xarray_has_load_and_road_coordinates(two_roads):
    ds = two_roads.to_xarray(objective="acc_rms")
    assert ds.travel_rms.dims == ("load", "road")
    np.testing.assert_array_equal(ds["load"].values, LOADS)
    assert ds["load"].attrs["units"] == "kg"
    assert list(ds["road"].values) == ["C 20 m/s", "B 30 m/s"]
    assert list(ds["road_class"].values) == ["C", "B"]
    np.testing.assert_array_equal(ds["speed"].values, [20.0, 30.0])
    np.testing.assert_array_equal(ds.travel_rms.values, two_roads.responses.travel_rms)
    assert int(ds.status) == Status.OK and ds.attrs["model"] == "tangent"


def test_c_is_shown_in_the_catalogue_unit(two_roads):
    d = two_roads
    # 1 m³/(s Pa) = 1e3 dm³ / (s 1e-5 bar) = 1e8 dm³/(s bar)
    assert_close(C_CATALOGUE, 1e3 / 1e-5, rtol=1e-15, what="m³/(s Pa) in dm³/(s bar)")
    text = f"{d.C * 1e8:.3g} dm³/(s bar)"
    assert text in repr(d) and text in d.message


def test_an_optimum_on_a_bound_names_the_bound_to_widen(two_roads):
    assert "V_20 upper" in two_roads.on_bound
    assert "widen V_20_bounds" in two_roads.message and "15 L" in two_roads.message


# ---------------------------------------------------------------- body frequency


@pytest.mark.slow
@pytest.mark.parametrize("model", ["tangent", "equivalent"])
def test_body_frequency_bounds_hold_against_eigenvalues(model):
    band = (1.30, 1.60)  # Hz: the unconstrained optimum's 400 kg body mode lies below 1.30
    d = design_hardware(
        TABLE1, LOADS, "C", 20.0, objective="acc_rms", body_frequency_bounds=band, grid=8,
        model=model, verify=False, **BOUNDS,
    )  # fmt: skip
    assert d.feasible, d.message
    ref = [body_frequency(m, d.V_20, R) for m, R in zip(LOADS, d.R_model)]
    assert_close(d.body_frequency, ref, rtol=1e-8, what="body frequency vs eigvals")
    assert np.all(np.array(ref) >= band[0] * (1 - 1e-7))
    assert np.all(np.array(ref) <= band[1] * (1 + 1e-7))
    assert any(a.startswith("body_frequency_min") for a in d.active), d.active
    free = design_hardware(TABLE1, LOADS, "C", 20.0, objective="acc_rms", grid=8, model=model,
                           verify=False, **BOUNDS)  # fmt: skip
    assert min(body_frequency(m, free.V_20, R) for m, R in zip(LOADS, free.R_model)) < band[0]
    if model == "tangent":
        assert_close(d.R_model, (1 - 0.9526) / (1.185 * d.C), rtol=1e-12, what="R_F")


# ---------------------------------------------------------------- infeasible, explained


def test_infeasible_returns_the_least_violation_design_and_names_load_case_and_limit():
    d = design_hardware(
        TABLE1, LOADS, roads=ROADS, objective="acc_rms", travel_limit=0.008, grid=8,
        **BOUNDS, **LINEAR,
    )  # fmt: skip
    assert not d.feasible and not d.converged and d.status == Status.INFEASIBLE
    assert 2e-3 <= d.V_20 <= 1.5e-2 and 1e-9 <= d.C <= 1e-7
    ref = _quad(d.V_20, d.C)
    assert_close(ref[..., 1].max(), 0.008 * (1 + d.least_violation), rtol=1e-6, what="violation")
    k, j = np.unravel_index(np.argmax(ref[..., 1]), (2, 2))
    cls, v = ROADS[j]
    assert d.binding == f"travel_rms at {LOADS[k]:g} kg on class {cls} at {v:g} m/s", d.binding
    assert "binding: " + d.binding in d.message and "least-violation design" in d.message


# ---------------------------------------------------------------- errors


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(roads=[("Z", 20.0)]), r"roads\[0\] class must be one of A, B"),
        (dict(roads=[("B", -1.0)]), r"roads\[0\] speed must be finite and > 0 m/s"),
        (dict(roads=[]), "roads must be a non-empty list"),
        (dict(roads=[("B",)]), "roads must be a non-empty list"),
        (dict(road_class="B", speed=20.0, roads=[("B", 20.0)]), "not both"),
        (dict(road_class="B"), "give road_class and speed"),
        (dict(), "give road_class and speed"),
        (dict(road_class="Q", speed=20.0), "road_class must be one of"),
        (dict(body_frequency_bounds=(2.0, 1.0)), r"body_frequency_bounds .*0 < f_lo < f_hi"),
        (dict(body_frequency_bounds=(0.0, 1.0)), r"body_frequency_bounds .*0 < f_lo < f_hi"),
        (dict(body_frequency_bounds=1.0), r"body_frequency_bounds must be a pair"),
        (dict(k_se=-1.0), r"k_se must be a finite number >= 0"),
        (dict(k_se=np.nan), r"k_se must be a finite number >= 0"),
        (dict(model="secant"), r"model must be one of 'equivalent', 'tangent'"),
        (dict(road_weights=[1.0, 1.0]), r"road_weights must be one finite value >= 0 per road"),
        (dict(road_weights=[-1.0]), r"road_weights must be one finite value >= 0 per road"),
        (dict(verify_paths=7), r"verify_paths must be an integer >= 8"),
        (dict(verify_duration=-1.0), r"verify_duration must be finite and > 0 s"),
        (dict(verify_burn_in=40.0), r"verify_burn_in must lie in \(0, verify_duration\)"),
        (dict(verify_dt=10.0), r"verify_dt must lie in \(0, verify_burn_in\)"),
        (dict(max_rounds=-1), r"max_rounds must be an integer >= 0"),
        (dict(contacts="stops"), r"contacts must be a jaxsusp.nonlinear.Contacts"),
    ],
)
def test_bad_new_arguments_are_refused_with_their_range(kwargs, message):
    args = dict(objective="acc_rms", **BOUNDS)
    args.update(kwargs)
    if "roads" not in kwargs and "road_class" not in kwargs and kwargs:
        args.update(road_class="C", speed=20.0)
    with pytest.raises(ValueError, match=message):
        design_hardware(TABLE1, LOADS, **args)


# ---------------------------------------------------------------- the planted failure


def datasheet_car():
    height = np.linspace(0.10, 0.22, 13)
    gauge = np.array([3e5, 5e5, 7e5])
    dh = height - 0.16
    forces = np.round(gauge[:, None] * (0.0170 - 0.090 * dh + 0.6 * dh**2 - 4.0 * dh**3), -1)
    spring = AirSpring.from_datasheet(height, gauge, forces, 0.0030 + 0.0172 * dh + 0.02 * dh**2)
    return QuarterCar(spring=spring, h_0=0.16, m_s=350.0, m_u=45.0, k_t=2.5e5, V_20=0.008)


# The planted failure: on class B at 25 m/s a travel limit of 10 mm RMS drives the
# linear (tangent) design to a small C (4.3e-8), where the orifice chokes: the nonlinear
# car's tyre load is about 1.4x the linear one there (0.46 against 0.33 at 350 kg), far
# over the 0.38 limit that the linear answer meets on its own model. At C near 1e-7 the
# car meets both limits, which the equivalent-linear design finds.
TRAVEL, TYRE, ROAD = 0.010, 0.38, ("B", 25.0)
PLANTED = dict(
    objective="acc_wk_rms", travel_limit=TRAVEL, tyre_load_limit=TYRE,
    V_20_bounds=(2e-3, 3e-2), C_bounds=(1e-9, 3e-7),
)  # fmt: skip


def _holds(d, k_se):
    """Every limit holds at SDE estimate + k_se SE, from the NonlinearCheck fields."""
    nl = d.nonlinear
    travel = nl.travel_rms + k_se * nl.travel_rms_se
    tyre = nl.tyre_load_ratio + k_se * nl.tyre_load_ratio_se
    return bool(np.all(travel <= TRAVEL) and np.all(tyre <= TYRE))


def _planted(paths, duration, burn_in, grid):
    car = datasheet_car()
    sim = dict(verify_paths=paths, verify_duration=duration, verify_burn_in=burn_in, grid=grid)
    sim["contacts"] = jaxsusp.nonlinear.Contacts(bump_travel=0.045, rebound_travel=0.045)
    linear = design_hardware(car, [350.0, 650.0], *ROAD, model="tangent", **sim, **PLANTED)
    designed = design_hardware(car, [350.0, 650.0], *ROAD, **sim, **PLANTED)
    return linear, designed


def _check_planted(linear, designed):
    # the linear answer is feasible on its own model, below the tyre limit there ...
    assert np.all(linear.responses.tyre_load_ratio <= TYRE * (1 + 1e-7))
    assert linear.responses.tyre_load_ratio[0] <= 0.9 * TYRE
    # ... and verification catches it: the SDE's tyre load at 350 kg exceeds the limit
    # by many standard errors, and the result names that limit, load and road case
    nl = linear.nonlinear
    assert linear.verified == _holds(linear, 2.0)
    assert not linear.verified and not linear.converged and not linear.feasible
    assert (nl.tyre_load_ratio[0] - TYRE) / nl.tyre_load_ratio_se[0] >= 4.0, nl
    assert linear.binding.startswith("tyre_load_ratio at 350 kg on class B at 25 m/s")
    assert "not verified: tyre_load_ratio at 350 kg on class B at 25 m/s" in linear.message
    # tightening the tangent model cannot reach the car's passing designs: it says so,
    # without claiming that none exists (STALLED, not INFEASIBLE)
    if "nothing in the bounds meets" in linear.message:
        assert linear.status == Status.STALLED and "model='equivalent'" in linear.message
    # the default (equivalent model, verify) design holds on the nonlinear car
    assert designed.model == "equivalent" and designed.verified, designed.message
    assert _holds(designed, 2.0) and designed.status == Status.OK
    assert "verified on the nonlinear car" in designed.message
    assert designed.nonlinear.tyre_load_ratio.shape == (2,) and np.all(designed.nonlinear.ok)


@pytest.fixture(scope="module")
def planted_short():
    return _planted(paths=8, duration=12.0, burn_in=2.0, grid=12)


@pytest.mark.slow
def test_planted_failure_is_caught_and_the_design_verified(planted_short):
    _check_planted(*planted_short)


@pytest.mark.slow
def test_verify_and_tightening_rounds_report_honestly(planted_short):
    linear, designed = planted_short
    for d in (linear, designed):
        assert d.nonlinear.k_se == 2.0 and d.nonlinear.n_paths == 8
        assert d.verified == (d.status == Status.OK)
        assert (d.rounds > 0) == ("re-solve" in d.message)
    assert ("not verified" in linear.message) == (not linear.verified)
    # the equivalent design meets the tyre limit on its own model too
    assert designed.responses.tyre_load_ratio[0] <= TYRE * (1 + 1e-7)


@pytest.mark.slow
def test_planted_failure_full():
    linear, designed = _planted(paths=16, duration=30.0, burn_in=5.0, grid=30)
    _check_planted(linear, designed)
    # the standard errors reach 1 % of each limit with the equivalent-linear control variate
    nl = designed.nonlinear
    assert np.all(nl.travel_rms_se <= 0.01 * TRAVEL) and np.all(
        nl.tyre_load_ratio_se <= 0.01 * TYRE
    )


def test_verify_false_gives_no_check_and_status_of_the_model():
    d = design_hardware(TABLE1, LOADS, "C", 20.0, objective="acc_rms", travel_limit=0.014,
                        grid=8, **BOUNDS, **LINEAR)  # fmt: skip
    assert d.nonlinear is None and not d.verified and d.status == Status.OK
    assert jaxsusp.Status(d.status).name == "OK"
