"""The linear model: the car and its air spring, the dimensionless design, hardware sizing,
transfer functions, poles and step responses (docs/model.md §1-§5, §8)."""

from .._deprecate import deprecated_attributes as _deprecated_attributes
from .car import QuarterCar as QuarterCar
from .car_mapping import CarDescription as CarDescription
from .car_mapping import car_from_mapping as car_from_mapping
from .car_mapping import parse_car as parse_car
from .car_mapping import spring_from_csv as spring_from_csv
from .design import ConventionalDesign as ConventionalDesign
from .design import Design as Design
from .loads import reachable_loads as reachable_loads
from .loads import spring_force as spring_force
from .loads import static_height as static_height
from .poles import LimitFrequencies as LimitFrequencies
from .poles import limit_frequencies as limit_frequencies
from .poles import natural_frequencies as natural_frequencies
from .polynomials import poly_roots as poly_roots
from .sizing import B_STAR as B_STAR
from .sizing import MAX_VOLUME_RATIO as MAX_VOLUME_RATIO
from .sizing import HardwareSizing as HardwareSizing
from .sizing import ImplausibleHardwareWarning as ImplausibleHardwareWarning
from .sizing import conductance as conductance
from .sizing import hardware as hardware  # deprecated: size_hardware
from .sizing import orifice_resistance as orifice_resistance
from .sizing import physical_designs as physical_designs
from .sizing import size_hardware as size_hardware
from .sizing import volume_check as volume_check
from .spring import VOLUME_SLOPE_RANGE as VOLUME_SLOPE_RANGE
from .spring import AirSpring as AirSpring
from .spring import DatasheetFit as DatasheetFit
from .spring import ImplausibleSpringWarning as ImplausibleSpringWarning
from .spring import LinearAirSpring as LinearAirSpring
from .spring import TabulatedAirSpring as TabulatedAirSpring
from .step import StepResponse as StepResponse
from .step import step_response as step_response
from .transfer import CRITERIA_NUMERATORS as CRITERIA_NUMERATORS
from .transfer import Transmissibility as Transmissibility
from .transfer import transmissibility as transmissibility

__all__ = [
    "AirSpring",
    "B_STAR",
    "CRITERIA_NUMERATORS",
    "CarDescription",
    "ConventionalDesign",
    "DatasheetFit",
    "Design",
    "HardwareSizing",
    "ImplausibleHardwareWarning",
    "ImplausibleSpringWarning",
    "LimitFrequencies",
    "LinearAirSpring",
    "MAX_VOLUME_RATIO",
    "QuarterCar",
    "StepResponse",
    "TabulatedAirSpring",
    "Transmissibility",
    "VOLUME_SLOPE_RANGE",
    "car_from_mapping",
    "conductance",
    "limit_frequencies",
    "natural_frequencies",
    "orifice_resistance",
    "parse_car",
    "physical_designs",
    "poly_roots",
    "reachable_loads",
    "size_hardware",
    "spring_force",
    "spring_from_csv",
    "static_height",
    "step_response",
    "transmissibility",
    "volume_check",
]

__getattr__ = _deprecated_attributes(
    __name__, {"Hardware": (lambda: HardwareSizing, "jaxsusp.model.HardwareSizing")}
)
