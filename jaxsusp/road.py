"""Random roads and ride comfort in physical units (ISO 8608 roads, ISO 2631-1 Wk).

Compatibility alias: the code lives in `jaxsusp.criteria` (roads, Wk, Lyapunov) and
`jaxsusp.studies.comfort` (the comfort optimum); see docs/model.md §9.
"""

from .criteria.lyapunov import lyapunov_block as lyapunov_block
from .criteria.road import CRITERIA as CRITERIA
from .criteria.road import N0 as N0
from .criteria.road import ROAD_CLASSES as ROAD_CLASSES
from .criteria.road import RoadResponse as RoadResponse
from .criteria.road import _system as _system  # noqa: F401  (old private path, used by tests)
from .criteria.road import random_road_response as random_road_response
from .criteria.road import road_criterion as road_criterion
from .criteria.road import road_psd as road_psd
from .criteria.road import road_response as road_response
from .criteria.road import road_velocity_psd as road_velocity_psd
from .criteria.wk import WK_PARAMETERS as WK_PARAMETERS
from .criteria.wk import wk_weighting as wk_weighting
from .optimise.comfort import ComfortOptimum as ComfortOptimum
from .optimise.comfort import comfort_optimum as comfort_optimum
