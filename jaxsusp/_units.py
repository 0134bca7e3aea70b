"""The one table of units: every quantity that jaxsusp stores or exports, by name.

The exporters (`jaxsusp._xarray`, the sweep stores) and the car's field table
(`jaxsusp.model.car.FIELDS`) read their units here. Units follow UDUNITS (as CF and
xarray expect): ``"1"`` for a dimensionless quantity, ``^`` for powers. A name that is
not here is dimensionless (`unit`). What a quantity means (``|Z_s / Z|``, say) is its
long name, not its unit.
"""

from __future__ import annotations

UNITS = {
    # the car (QuarterCar fields and its spring at the trim height)
    "P_A": "Pa",
    "g": "m/s^2",
    "n": "1",
    "R": "J/(kg K)",
    "T_0": "K",
    "rho_ANR": "kg/m^3",
    "T_ANR": "K",
    "h_0": "m",
    "A_0": "m^2",
    "alpha": "m",
    "v": "m^2",
    "V_10": "m^3",
    "V_20": "m^3",
    "m_s": "kg",
    "m_u": "kg",
    "k_t": "N/m",
    # the orifice
    "R_F": "Pa/(kg/s)",
    "C": "m^3/(s Pa)",
    # the dimensionless design and the linear criteria
    **{f"eps{i}": "1" for i in range(1, 5)},
    "xi": "1",
    "U": "1",
    "Phi": "1",
    "gamma": "1",
    # the road, in SI units
    "speed": "m/s",
    "acc_rms": "m/s^2",
    "acc_wk_rms": "m/s^2",
    "travel_rms": "m",
    "tyre_force_rms": "N",
    "tyre_load_ratio": "1",
    # the nonlinear car's harmonic response: amplitudes over the road amplitude
    "amplitude": "m",
    "frequency": "Hz",
    "z_s": "1",
    "z_u": "1",
    "travel": "1",
    "tyre_force": "1",
    "phase_z_s": "rad",
    "phase_z_u": "rad",
    "phase_travel": "rad",
    "phase_tyre_force": "rad",
    # outcome of a case (every result type and store): a jaxsusp.Status code (OK 0 ...
    # FAILED 4, Status.describe says what each means), and its boolean view
    "status": "1",
    "converged": "1",
    # coordinates of studies
    "load": "kg",
    "b": "1",
    "level": "1",
}
"""Unit of each named quantity (UDUNITS; ``"1"`` when dimensionless)."""


def unit(name: str) -> str:
    """The unit of ``name`` (`UNITS`), ``"1"`` for a name not in the table.

    Examples
    --------
    >>> unit("V_20"), unit("converged")
    ('m^3', '1')
    """
    return UNITS.get(name, "1")


def display(units: str) -> str:
    """``units`` as people read it in a message: ``"m^3"`` -> ``"m³"``, ``"1"`` -> ``""``.

    Examples
    --------
    >>> display("kg/m^3"), display("1")
    ('kg/m³', '')
    """
    return "" if units == "1" else units.replace("^2", "²").replace("^3", "³")
