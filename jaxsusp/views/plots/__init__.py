"""Matplotlib figures from computed results: one function per kind of figure.

Every function takes results that jaxsusp computed (arrays, result tuples or a
`SweepResult` / ``.npz`` path), returns a `matplotlib.figure.Figure` (a
`DisplayFigure`, which draws itself as the last expression of a notebook cell),
labels its axes with symbols and units, and never calls ``plt.show()``.
"""

from ._base import CRITERION_FIELD as CRITERION_FIELD
from ._base import CRITERION_LABEL as CRITERION_LABEL
from ._base import PHI_LABEL as PHI_LABEL
from ._base import QUANTITY_LABEL as QUANTITY_LABEL
from ._base import STEP_LABEL as STEP_LABEL
from ._base import DisplayFigure as DisplayFigure
from .curves import frequency_responses as frequency_responses  # deprecated: magnitude_curves
from .curves import linear_vs_nonlinear as linear_vs_nonlinear
from .curves import magnitude_curves as magnitude_curves
from .curves import step_panels as step_panels
from .curves import three_point_comparison as three_point_comparison
from .curves import time_responses as time_responses
from .curves import transmissibility_panels as transmissibility_panels
from .planes import criterion_vs_phi as criterion_vs_phi
from .planes import eps2_eps4_line as eps2_eps4_line
from .planes import optimum_locus as optimum_locus  # deprecated: optimum_locus_panels
from .planes import optimum_locus_panels as optimum_locus_panels
from .planes import parameter_effect as parameter_effect
from .planes import ride_handling_crossing as ride_handling_crossing
