"""Criteria of a design: exact RMS integrals over a frequency band, and the stationary
response to ISO 8608 random roads with the ISO 2631-1 Wk weighting (docs/model.md §6, §9)."""

from .._deprecate import deprecated_attributes as _deprecated_attributes
from .integrals import RMS as RMS
from .integrals import SquaredIntegrals as SquaredIntegrals
from .integrals import log_ratio_integrals as log_ratio_integrals
from .integrals import rms as rms
from .integrals import squared_integrals as squared_integrals
from .integrals import traced_rms as traced_rms
from .integrals import traced_squared_integrals as traced_squared_integrals
from .lyapunov import lyapunov_block as lyapunov_block
from .road import N0 as N0
from .road import ROAD_CLASSES as ROAD_CLASSES
from .road import ROAD_CRITERIA as ROAD_CRITERIA
from .road import STATES as STATES
from .road import RoadResponse as RoadResponse
from .road import criterion_field as criterion_field
from .road import random_road_response as random_road_response
from .road import road_criterion as road_criterion
from .road import road_psd as road_psd
from .road import road_response as road_response
from .road import road_state_covariance as road_state_covariance
from .road import road_velocity_psd as road_velocity_psd
from .road import traced_road_field as traced_road_field
from .state_space import ROAD_OUTPUTS as ROAD_OUTPUTS
from .state_space import RoadStateSpace as RoadStateSpace
from .state_space import WkStateSpace as WkStateSpace
from .state_space import road_state_space as road_state_space
from .state_space import wk_state_space as wk_state_space
from .wk import WK as WK
from .wk import WK_PARAMETERS as WK_PARAMETERS
from .wk import wk_weighting as wk_weighting

__getattr__ = _deprecated_attributes(
    __name__, {"CRITERIA": (lambda: ROAD_CRITERIA, "jaxsusp.criteria.ROAD_CRITERIA")}
)
