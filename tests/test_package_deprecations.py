"""Each renamed name stays one release as a deprecation that warns (never a silent alias),
and gives what the new name gives."""

import warnings

import jax.numpy as jnp
import numpy as np
import pytest
from tolerance import assert_close

import jaxsusp
from jaxsusp import criteria, model


def test_hardware_warns_and_is_size_hardware():
    car = jaxsusp.QuarterCar.paper_table1()
    new = jaxsusp.size_hardware(car, 2.0, 1.0, b_star=0.9, max_volume_ratio=20.0)
    with pytest.deprecated_call(match="size_hardware"):
        old = jaxsusp.hardware(car, 2.0, 1.0, 0.9, 20.0)  # the old positional signature
    assert type(old) is jaxsusp.HardwareSizing
    for a, b in zip(old, new):
        assert_close(a, b, rtol=0.0)


@pytest.mark.parametrize("module", [jaxsusp, model])
def test_hardware_class_warns_and_is_hardware_sizing(module):
    with pytest.deprecated_call(match="HardwareSizing"):
        assert module.Hardware is jaxsusp.HardwareSizing
    with pytest.raises(AttributeError, match="no attribute 'Hardwar'"):
        module.Hardwar  # noqa: B018  (a typo is still an AttributeError)


def test_linear_random_road_response_warns_and_is_road_response_of_the_car_design():
    car = jaxsusp.QuarterCar.paper_table1()
    with pytest.deprecated_call(match=r"road_response\(car.design\(R_F\)"):
        old = criteria.random_road_response(car, 2e6, "C", 20.0)
    new = criteria.road_response(car.design(2e6), car, "C", 20.0)
    for a, b in zip(old, new):
        assert_close(a, b, rtol=0.0)


def test_nonlinear_step_response_warns_and_is_simulate_step():
    from jaxsusp import nonlinear

    car, orifice, ts = jaxsusp.QuarterCar(), nonlinear.Orifice(5e-9), jnp.linspace(0.0, 0.2, 5)
    new = nonlinear.simulate_step(car, orifice, 0.01, 0.2, ts)
    with pytest.deprecated_call(match="simulate_step"):
        old = nonlinear.step_response(car, orifice, 0.01, 0.2, ts)
    with pytest.deprecated_call(match="SimulatedStep"):
        assert nonlinear.StepResponse is nonlinear.SimulatedStep
    assert type(old) is nonlinear.SimulatedStep
    np.testing.assert_array_equal(old.z_s, new.z_s)


def test_the_new_names_do_not_warn():
    car = jaxsusp.QuarterCar.paper_table1()
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        jaxsusp.size_hardware(car, 2.0, 1.0)
        criteria.road_response(car.design(2e6), car, "C", 20.0)
        assert jaxsusp.HardwareSizing is model.HardwareSizing


def test_criteria_criteria_warns_and_is_road_criteria():
    with pytest.deprecated_call(match="ROAD_CRITERIA"):
        assert criteria.CRITERIA is criteria.ROAD_CRITERIA
    assert criteria.ROAD_CRITERIA["comfort_iso2631"] == "acc_wk_rms"
    with pytest.raises(AttributeError, match="no attribute 'CRITERIO'"):
        criteria.CRITERIO  # noqa: B018


def test_the_optimum_locus_plot_warns_and_is_optimum_locus_panels():
    pytest.importorskip("matplotlib")
    from types import SimpleNamespace

    from jaxsusp.views import plots

    locus = SimpleNamespace(eps2=[2.0, 3.0], eps4=[1.0, 1.5])
    new = plots.optimum_locus_panels([0.1, 0.2], locus)
    with pytest.deprecated_call(match="optimum_locus_panels"):
        old = plots.optimum_locus([0.1, 0.2], locus)
    for a, b in zip(old.axes, new.axes, strict=True):
        np.testing.assert_array_equal(a.lines[0].get_ydata(), b.lines[0].get_ydata())
    assert plots.optimum_locus.__name__ == "optimum_locus"


def test_the_frequency_responses_plot_warns_and_is_magnitude_curves():
    pytest.importorskip("matplotlib")
    from jaxsusp.views import plots

    x, curves = np.linspace(0.0, 5.0, 6), {"flat": np.ones(6)}
    new = plots.magnitude_curves(x, curves, logy=True)
    with pytest.deprecated_call(match="magnitude_curves"):
        old = plots.frequency_responses(x, curves, logy=True)
    np.testing.assert_array_equal(
        old.axes[0].lines[0].get_ydata(), new.axes[0].lines[0].get_ydata()
    )


def test_nonlinear_optimum_orifice_warns_and_is_the_optimiser():
    """Moved to jaxsusp.optimise (the optimisers' home); the old names warn one release and
    give the same objects, read lazily (nonlinear imports nothing from optimise: the
    layout test)."""
    from jaxsusp import nonlinear, optimise

    with pytest.deprecated_call(match=r"jaxsusp\.optimise\.optimum_orifice"):
        assert nonlinear.optimum_orifice is optimise.optimum_orifice
    with pytest.deprecated_call(match=r"jaxsusp\.optimise\.OrificeOptimum"):
        from jaxsusp.nonlinear import OrificeOptimum
    assert OrificeOptimum is optimise.OrificeOptimum
    assert "optimum_orifice" not in nonlinear.__all__


def test_nonlinear_random_road_response_warns_and_calls_simulate_road(monkeypatch):
    from jaxsusp.nonlinear import random_road

    seen = []
    monkeypatch.setattr(random_road, "simulate_road", lambda *a, **k: seen.append((a, k)) or "r")
    with pytest.warns(DeprecationWarning, match="simulate_road"):
        out = random_road.random_road_response("car", "orifice", "A", 1.0, n_paths=3)
    assert out == "r" and seen == [(("car", "orifice", "A", 1.0), {"n_paths": 3})]
