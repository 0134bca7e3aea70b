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
