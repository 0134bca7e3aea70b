"""The nonlinear quarter car of docs/model.md §7, integrated with diffrax.

ISO 6358 orifice (`orifice`), road profiles (`roads`), the vector field on
scaled states (`field`), time histories (`simulate`), linearisations
(`linearised`), periodic steady states (`periodic`) and the orifice optimised
through them (`optimum`). Every solve uses
``throw=False``; each case carries its diffrax result, a ``physical`` flag
(False when a volume, area or pressure became non-positive, which stops that
case) and ``ok``. One bad case never aborts a batch.
"""

from ..model.hardware import B_STAR as B_STAR
from ._steady import FrequencyResponse as FrequencyResponse
from .contacts import Contacts as Contacts
from .equivalent import EquivalentRoadResponse as EquivalentRoadResponse
from .equivalent import equivalent_road_response as equivalent_road_response
from .linearised import LinearFrequencyResponse as LinearFrequencyResponse
from .linearised import describing_resistance as describing_resistance
from .linearised import linear_frequency_response as linear_frequency_response
from .optimum import OrificeOptimum as OrificeOptimum
from .optimum import optimum_orifice as optimum_orifice
from .orifice import Orifice as Orifice
from .orifice import iso6358_flow as iso6358_flow
from .orifice import secant_resistance as secant_resistance
from .orifice import tangent_resistance as tangent_resistance
from .periodic import frequency_response as frequency_response
from .random_road import RandomRoadResponse as RandomRoadResponse
from .random_road import random_road_response as random_road_response
from .random_road import simulate_road as simulate_road
from .roads import Harmonic as Harmonic
from .roads import RoadFunction as RoadFunction
from .roads import Step as Step
from .roads import harmonic as harmonic
from .roads import step as step
from .simulate import Simulation as Simulation
from .simulate import StepResponse as StepResponse
from .simulate import simulate as simulate
from .simulate import step_response as step_response

__all__ = [
    "B_STAR",
    "Contacts",
    "EquivalentRoadResponse",
    "FrequencyResponse",
    "Harmonic",
    "LinearFrequencyResponse",
    "Orifice",
    "OrificeOptimum",
    "RandomRoadResponse",
    "RoadFunction",
    "Simulation",
    "Step",
    "StepResponse",
    "describing_resistance",
    "equivalent_road_response",
    "frequency_response",
    "harmonic",
    "iso6358_flow",
    "linear_frequency_response",
    "optimum_orifice",
    "random_road_response",
    "secant_resistance",
    "simulate",
    "simulate_road",
    "step",
    "step_response",
    "tangent_resistance",
]
