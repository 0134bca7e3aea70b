"""The nonlinear quarter car of docs/model.md §7, integrated with diffrax.

ISO 6358 orifice (`orifice`), road profiles (`profiles`), the vector field on
scaled states (`field`), time histories (`simulate`), random roads (`simulate_road`,
and its SDE in SI with its ShARK integrator, `stochastic`), linearisations
(`linearised`), periodic steady states (`periodic`) and a band criterion of them
with its exact derivative in log C (`band`; `jaxsusp.optimise.optimum_orifice`
minimises it). Every solve uses
``throw=False``; each case carries its diffrax result, a ``physical`` flag
(False when a volume, area or pressure became non-positive, which stops that
case) and ``ok``. One bad case never aborts a batch.
"""

import importlib as _importlib

from .._deprecate import deprecated_attributes as _deprecated_attributes
from ..model.sizing import B_STAR as B_STAR
from ._steady import FrequencyResponse as FrequencyResponse
from .band import BandCriterion as BandCriterion
from .band import band_criterion as band_criterion
from .contacts import Contacts as Contacts
from .equivalent import EquivalentRoadResponse as EquivalentRoadResponse
from .equivalent import equivalent_road_response as equivalent_road_response
from .linearised import LinearFrequencyResponse as LinearFrequencyResponse
from .linearised import describing_resistance as describing_resistance
from .linearised import linear_frequency_response as linear_frequency_response
from .orifice import Orifice as Orifice
from .orifice import iso6358_flow as iso6358_flow
from .orifice import secant_resistance as secant_resistance
from .orifice import tangent_resistance as tangent_resistance
from .periodic import PeriodicState as PeriodicState
from .periodic import frequency_response as frequency_response
from .periodic import periodic_state as periodic_state
from .profiles import Harmonic as Harmonic
from .profiles import RoadFunction as RoadFunction
from .profiles import Step as Step
from .profiles import harmonic as harmonic
from .profiles import step as step
from .random_road import RandomRoadResponse as RandomRoadResponse
from .random_road import random_road_response as random_road_response
from .random_road import simulate_road as simulate_road
from .road_linear import road_step_bias as road_step_bias
from .road_linear import road_window_mean_square as road_window_mean_square
from .stochastic import ROAD_SDE_STATE as ROAD_SDE_STATE
from .stochastic import ROAD_SDE_SUMS as ROAD_SDE_SUMS
from .stochastic import RoadSDE as RoadSDE
from .stochastic import brownian_increments as brownian_increments
from .stochastic import integrate_sde as integrate_sde
from .stochastic import road_sde as road_sde
from .time_histories import SimulatedStep as SimulatedStep
from .time_histories import Simulation as Simulation
from .time_histories import simulate as simulate
from .time_histories import simulate_step as simulate_step
from .time_histories import step_response as step_response  # deprecated: simulate_step

__all__ = [
    "BandCriterion",
    "Contacts",
    "EquivalentRoadResponse",
    "FrequencyResponse",
    "Harmonic",
    "LinearFrequencyResponse",
    "Orifice",
    "PeriodicState",
    "ROAD_SDE_STATE",
    "ROAD_SDE_SUMS",
    "RandomRoadResponse",
    "RoadSDE",
    "RoadFunction",
    "SimulatedStep",
    "Simulation",
    "Step",
    "band_criterion",
    "brownian_increments",
    "describing_resistance",
    "equivalent_road_response",
    "frequency_response",
    "harmonic",
    "integrate_sde",
    "iso6358_flow",
    "linear_frequency_response",
    "periodic_state",
    "random_road_response",
    "road_sde",
    "road_step_bias",
    "road_window_mean_square",
    "secant_resistance",
    "simulate",
    "simulate_step",
    "simulate_road",
    "step",
    "tangent_resistance",
]


def _optimise(name):
    """``jaxsusp.optimise.<name>``, imported only when a deprecated name is read: the
    optimiser sits above this layer (it imports nonlinear), so the pointer is lazy."""
    return lambda: getattr(_importlib.import_module("jaxsusp.optimise"), name)


__getattr__ = _deprecated_attributes(
    __name__,
    {
        "StepResponse": (lambda: SimulatedStep, "jaxsusp.nonlinear.SimulatedStep"),
        "optimum_orifice": (_optimise("optimum_orifice"), "jaxsusp.optimise.optimum_orifice"),
        "OrificeOptimum": (_optimise("OrificeOptimum"), "jaxsusp.optimise.OrificeOptimum"),
    },
)
