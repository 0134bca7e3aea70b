"""The physical quarter car on its air spring, SI units (docs/model.md §1-§2, §11)."""

from __future__ import annotations

import math

import equinox as eqx
import numpy as np

from .._units import UNITS, display
from .._validate import check_interval, is_traced
from .design import Design
from .loads import reachable_loads, static_height
from .spring import AirSpring, LinearAirSpring


def _u(name: str) -> str:
    return display(UNITS[name])


FIELDS = {
    # name: (meaning, unit (from jaxsusp._units), lower bound, upper bound, lower bound included)
    "P_A": ("atmospheric pressure", _u("P_A"), 0.0, math.inf, False),
    "g": ("gravitational acceleration", _u("g"), 0.0, math.inf, False),
    "n": ("polytropic index, 1 = isothermal, 1.4 = adiabatic", _u("n"), 1.0, 2.0, True),
    "R": ("specific gas constant of air", _u("R"), 0.0, math.inf, False),
    "T_0": ("gas temperature at rest", _u("T_0"), 0.0, math.inf, False),
    "rho_ANR": ("ISO 8778 reference air density", _u("rho_ANR"), 0.0, math.inf, False),
    "T_ANR": ("ISO 8778 reference temperature", _u("T_ANR"), 0.0, math.inf, False),
    "h_0": ("static (trim) spring height", _u("h_0"), 0.0, math.inf, False),
    "A_0": ("effective area A_e(h_0) of the spring", _u("A_0"), 0.0, math.inf, False),
    "alpha": ("dA_e/dh at h_0 (negative: area stiffness)", _u("alpha"), -math.inf, math.inf, False),
    "v": ("dV_1/dh at h_0", _u("v"), 0.0, math.inf, False),
    "V_10": ("spring volume V_1(h_0)", _u("V_10"), 0.0, math.inf, False),
    "V_20": ("reservoir volume", _u("V_20"), 0.0, math.inf, False),
    "m_s": ("sprung mass", _u("m_s"), 0.0, math.inf, False),
    "m_u": ("unsprung mass", _u("m_u"), 0.0, math.inf, False),
    "k_t": ("tyre stiffness", _u("k_t"), 0.0, math.inf, False),
}
"""Every `QuarterCar` quantity: meaning, SI unit and allowed range (checked on construction).

``A_0, alpha, v, V_10`` are the spring's values at the trim height h_0 (properties
taken from ``QuarterCar.spring``); the others are fields."""

SPRING_VALUES = ("A_0", "alpha", "v", "V_10")
"""The `FIELDS` entries that the air spring gives at h_0 (A_e, A_e', V_1', V_1)."""

_DEFAULT_SPRING = dict(A_0=0.01667, alpha=-0.1138, v=0.01686, V_10=0.00292)


class QuarterCar(eqx.Module):
    """Physical parameters of the quarter car on its air spring, SI units (docs/model.md §1, §11).

    The defaults are the vehicle of the paper's Table 1. The spring is an
    `AirSpring` (``spring=``), or, in the paper's keyword form, the linear laws
    given by ``A_0, alpha, v, V_10`` at the trim height ``h_0`` (not both).
    The car is linearised at h_0 with ``A_0 = A_e(h_0)``, ``alpha = A_e'(h_0)``,
    ``V_10 = V_1(h_0)`` and ``v = V_1'(h_0)`` (docs/model.md §11). Every value is
    validated on construction (outside `jax.jit`): one out of range raises a
    `ValueError` that names it, its meaning, unit and allowed range (see
    `FIELDS`). Fields may be arrays that broadcast together (a batch of cars for
    the nonlinear model); a tabulated spring's table is shared by the batch.

    Parameters
    ----------
    P_A : float
        Atmospheric pressure, Pa (default 1.0e5).
    g : float
        Gravitational acceleration, m/s² (9.81).
    n : float
        Polytropic index of the air, in [1, 2): 1 isothermal, 1.4 adiabatic (1.4).
    R : float
        Specific gas constant of air, J/(kg K) (287.05).
    T_0 : float
        Gas temperature at rest, K (293.15).
    rho_ANR : float
        ISO 8778 reference air density, kg/m³ (1.185).
    T_ANR : float
        ISO 8778 reference air temperature, K (293.15).
    h_0 : float
        Static (trim) height of the air spring, m (0.165); inside a tabulated spring's table.
    A_0 : float, optional
        Linear laws only: effective area at h_0, m² (0.01667).
    alpha : float, optional
        Linear laws only: dA_e/dh, m (-0.1138; negative gives area stiffness).
    v : float, optional
        Linear laws only: dV_1/dh, m² (0.01686).
    V_10 : float, optional
        Linear laws only: spring volume at h_0, m³ (0.00292).
    V_20 : float
        Reservoir volume, m³ (0.012).
    m_s : float
        Sprung mass, kg (285).
    m_u : float
        Unsprung mass, kg (50).
    k_t : float
        Tyre stiffness, N/m (80000).
    spring : AirSpring, optional
        An `AirSpring` (keyword only); default the linear laws above.

    Raises
    ------
    ValueError
        for a value out of range, a trim height outside the spring's table, or
        both ``spring`` and a linear-law value.

    Notes
    -----
    Derived quantities of docs/model.md §2 are properties: ``P_0`` (Pa),
    ``k_v1, k_v12, k_a, k_s, k_sv`` (N/m), ``C_2`` (kg/Pa), ``omega_s`` (rad/s), and
    the dimensionless ``eps1, eps2, eps3``; ``eps4(R_F)`` and ``design(R_F)`` add the
    orifice. The spring geometry at a height h is ``area(h)`` and ``volume(h)``;
    ``with_load`` gives the car at another sprung mass.

    Examples
    --------
    >>> import jaxsusp
    >>> car = jaxsusp.QuarterCar.paper_table1()
    >>> round(float(car.k_s), 1)
    55162.0
    >>> jaxsusp.QuarterCar(m_s=350.0).m_s
    350.0
    """

    P_A: float
    g: float
    n: float
    R: float
    T_0: float
    rho_ANR: float
    T_ANR: float
    h_0: float
    spring: AirSpring
    V_20: float
    m_s: float
    m_u: float
    k_t: float

    def __init__(
        self,
        P_A=1.0e5,
        g=9.81,
        n=1.4,
        R=287.05,
        T_0=293.15,
        rho_ANR=1.185,
        T_ANR=293.15,
        h_0=0.165,
        A_0=None,
        alpha=None,
        v=None,
        V_10=None,
        V_20=0.012,
        m_s=285.0,
        m_u=50.0,
        k_t=80000.0,
        *,
        spring: AirSpring | None = None,
    ):
        linear = dict(A_0=A_0, alpha=alpha, v=v, V_10=V_10)
        if spring is None:
            law = {k: _DEFAULT_SPRING[k] if x is None else x for k, x in linear.items()}
            spring = LinearAirSpring(h_0, law["A_0"], law["alpha"], law["V_10"], law["v"])
        elif any(x is not None for x in linear.values()):
            given = ", ".join(k for k, x in linear.items() if x is not None)
            raise ValueError(
                f"QuarterCar takes either spring= or the linear laws (A_0, alpha, v, V_10), "
                f"not both; got spring and {given}"
            )
        self.P_A, self.g, self.n, self.R, self.T_0 = P_A, g, n, R, T_0
        self.rho_ANR, self.T_ANR, self.h_0, self.spring = rho_ANR, T_ANR, h_0, spring
        self.V_20, self.m_s, self.m_u, self.k_t = V_20, m_s, m_u, k_t

    def __check_init__(self):
        if not isinstance(self.spring, AirSpring):
            raise ValueError(f"QuarterCar.spring must be an AirSpring; got {self.spring!r}")
        names = [k for k in FIELDS if k not in SPRING_VALUES]
        for name in names + ["spring"] + list(SPRING_VALUES):
            if name == "spring":
                _check_trim_height(self.spring, self.h_0)
                continue
            meaning, unit, lo, hi, closed = FIELDS[name]
            label = f"{meaning}, {unit}" if unit else meaning
            check_interval(
                f"QuarterCar.{name} ({label})",
                getattr(self, name),
                lo,
                hi,
                unit=unit,
                closed_lo=closed,
            )

    def __repr__(self) -> str:
        def show(x):
            if is_traced(x):
                return "<traced>"
            a = np.asarray(x)
            return f"{float(a):.6g}" if a.ndim == 0 else f"array(shape={a.shape})"

        body = ", ".join(f"{k}={show(getattr(self, k))}" for k in FIELDS)
        if not isinstance(self.spring, LinearAirSpring):
            body += f", spring={self.spring!r}"
        return f"QuarterCar({body})"

    def area(self, h):
        """Effective area A_e(h) of the spring at height h (m), in m² (``spring.area``)."""
        return self.spring.area(h)

    def volume(self, h):
        """Spring volume V_1(h) at height h (m), in m³ (``spring.volume``)."""
        return self.spring.volume(h)

    @property
    def A_0(self):
        """Effective area A_e(h_0) at the trim height, m²."""
        return self.spring.area(self.h_0)

    @property
    def alpha(self):
        """Area slope dA_e/dh at the trim height, m."""
        return self.spring.area_slope(self.h_0)

    @property
    def V_10(self):
        """Spring volume V_1(h_0) at the trim height, m³."""
        return self.spring.volume(self.h_0)

    @property
    def v(self):
        """Volume slope dV_1/dh at the trim height, m²."""
        return self.spring.volume_slope(self.h_0)

    @property
    def air_mass(self):
        """Air in spring and reservoir at rest, P_0 (V_10 + V_20) / (R T_0), kg."""
        return self.P_0 * (self.V_10 + self.V_20) / (self.R * self.T_0)

    def with_load(self, m_s, levelled: bool = True) -> QuarterCar:
        """The car at another sprung mass m_s (kg), levelled or not (docs/model.md §11).

        Levelled (a levelling valve): the trim height h_0 stays and the rest
        pressure becomes P_0 = P_A + m_s g / A_e(h_0). Unlevelled: the air mass of
        this car is kept and the new trim height h solves
        ``(P(h) - P_A) A_e(h) = m_s g`` with ``P(h) = P_0 (V_1(h_0) + V_20) / (V_1(h) + V_20)``
        (isothermal over spring and reservoir).

        Parameters
        ----------
        m_s
            New sprung mass, kg, > 0 (a scalar or an array broadcasting with the car).
        levelled
            True: keep h_0; False: keep the air mass.

        Returns
        -------
        QuarterCar
            the same car with m_s (and, unlevelled, h_0) replaced.

        Raises
        ------
        ValueError
            for m_s not positive, or (unlevelled, outside jit) a load the spring
            cannot carry inside its table: the message names the load and the
            reachable range in kg.

        Examples
        --------
        >>> import jaxsusp
        >>> car = jaxsusp.QuarterCar.paper_table1()
        >>> round(float(car.with_load(400.0, levelled=False).h_0), 4)
        0.1215
        """
        check_interval("m_s (sprung mass, kg)", m_s, 0.0, unit="kg")
        if levelled:
            return eqx.tree_at(lambda c: c.m_s, self, m_s)
        if not is_traced(self, m_s):
            lo, hi = reachable_loads(self)
            if np.any(np.asarray(lo) >= np.asarray(hi)):
                raise ValueError(
                    "without levelling no height is a stable equilibrium: the spring's static "
                    "force (P - P_A) A_e, with this car's air mass, does not fall with height "
                    f"across {tuple(float(x) for x in self.spring.height_range())} m "
                    f"(it carries {float(np.max(hi)):g} kg at the lowest height and "
                    f"{float(np.min(lo)):g} kg at the highest); use levelled=True"
                )
            a = np.asarray(m_s, dtype=np.float64)
            bad = ~((a > lo) & (a < hi))
            if np.any(bad):
                raise ValueError(
                    f"load m_s = {float(a[bad].ravel()[0]):g} kg is out of reach unlevelled: "
                    f"with this car's air mass the spring carries ({float(np.min(lo)):g}, "
                    f"{float(np.max(hi)):g}) kg within its heights "
                    f"{tuple(float(x) for x in self.spring.height_range())} m"
                )
        h = static_height(self, m_s)
        return eqx.tree_at(lambda c: (c.h_0, c.m_s), self, (h, m_s))

    @classmethod
    def paper_table1(cls) -> QuarterCar:
        """The vehicle of the paper's Table 1 (the defaults)."""
        return cls()

    @property
    def P_0(self):
        """Absolute rest pressure P_A + m_s g / A_e(h_0), Pa."""
        return self.P_A + self.m_s * self.g / self.A_0

    @property
    def k_v1(self):
        """Volumetric stiffness of the spring alone, n P_0 v A_0 / V_10, N/m."""
        return self.n * self.P_0 * self.v * self.A_0 / self.V_10

    @property
    def k_v12(self):
        """Volumetric stiffness of spring and reservoir, n P_0 v A_0 / (V_10 + V_20), N/m."""
        return self.n * self.P_0 * self.v * self.A_0 / (self.V_10 + self.V_20)

    @property
    def k_a(self):
        """Area stiffness -alpha (P_0 - P_A), N/m."""
        return -self.alpha * (self.P_0 - self.P_A)

    @property
    def k_s(self):
        """Closed-orifice (high-frequency) stiffness k_v1 + k_a, N/m."""
        return self.k_v1 + self.k_a

    @property
    def k_sv(self):
        """Open-orifice (static) stiffness k_v12 + k_a, N/m."""
        return self.k_v12 + self.k_a

    @property
    def C_2(self):
        """Reservoir capacitance V_20 / (n R T_0), kg/Pa."""
        return self.V_20 / (self.n * self.R * self.T_0)

    @property
    def omega_s(self):
        """Reference frequency sqrt(k_s / m_s), rad/s."""
        return (self.k_s / self.m_s) ** 0.5

    @property
    def eps1(self):
        """Mass ratio m_u / m_s."""
        return self.m_u / self.m_s

    @property
    def eps2(self):
        """Stiffness ratio k_s / k_sv."""
        return self.k_s / self.k_sv

    @property
    def eps3(self):
        """Stiffness ratio k_s / k_t."""
        return self.k_s / self.k_t

    def relaxation_time(self, R_F):
        """T = R_F C_2 k_v12 / k_v1 in s, for an orifice resistance R_F in Pa/(kg/s)."""
        return R_F * self.C_2 * self.k_v12 / self.k_v1

    def eps4(self, R_F):
        """Dissipation factor omega_s T eps2 for an orifice resistance R_F in Pa/(kg/s)."""
        return self.omega_s * self.relaxation_time(R_F) * self.eps2

    def design(self, R_F) -> Design:
        """The dimensionless `Design` of this car with orifice resistance R_F (Pa/(kg/s)).

        Examples
        --------
        >>> import jaxsusp
        >>> d = jaxsusp.QuarterCar.paper_table1().design(8e6)
        >>> round(float(d.eps4), 4)
        4.6809
        """
        return Design(self.eps1, self.eps2, self.eps3, self.eps4(R_F))

    def with_reservoir(self, V_20) -> QuarterCar:
        """A copy of this car with another reservoir volume V_20 (m³)."""
        return eqx.tree_at(lambda c: c.V_20, self, V_20)


def _check_trim_height(spring, h_0):
    """Eager: h_0 must lie inside the spring's table (a linear spring has none)."""
    if is_traced(spring, h_0):
        return
    lo, hi = (float(x) for x in spring.height_range())
    a = np.asarray(h_0, dtype=np.float64)
    bad = ~((a >= lo) & (a <= hi))
    if np.any(bad):
        raise ValueError(
            f"QuarterCar.h_0 (static (trim) spring height, m) must lie in the spring's table "
            f"[{lo:g}, {hi:g}] m; got {float(a[bad].ravel()[0]):g}"
        )
