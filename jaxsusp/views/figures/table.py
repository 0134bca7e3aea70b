"""The figure set as data: one `FigureSpec` per file, in the paper's order."""

from __future__ import annotations

from . import combined, handling, linear, ride
from ._studies import FigureSpec

FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "fig01_linear_frequency_response.png",
        "Linear |Zs/Z| against f for seven R_F (Table 1 car).",
        linear.fig01,
    ),
    FigureSpec(
        "fig02_linear_vs_nonlinear.png",
        "Nonlinear (diffrax, Z = 2 mm) against linear (secant and tangent R_F), C = 5×10⁻⁹ and 8×10⁻⁸ m³/(s Pa).",
        linear.fig02,
    ),
    FigureSpec(
        "fig03_U_vs_Phi.png",
        "U against Phi for constant eps2, with the ride line of minima.",
        ride.fig03,
    ),
    FigureSpec(
        "fig04a_line_and_front.png",
        "Ride line of minima and Pareto front in the (Phi, U) plane.",
        ride.fig04a,
    ),
    FigureSpec(
        "fig04b_eps2_eps4_line.png", "eps4 against eps2 along the ride line of minima.", ride.fig04b
    ),
    FigureSpec("fig05a_effect_eps3.png", "Ride lines of minima for several eps3.", ride.fig05a),
    FigureSpec("fig05b_effect_eps1.png", "Ride lines of minima for several eps1.", ride.fig05b),
    FigureSpec(
        "fig06_alternatives.png",
        "The paper's point 1 and its alternatives 2 and 3 (ride).",
        ride.fig06,
    ),
    FigureSpec("fig07_three_points_u_eta.png", "u(r) and eta(r) of ride points 1-3.", ride.fig07),
    FigureSpec(
        "fig08_three_points_mu_step.png", "mu(r) and step response of ride points 1-3.", ride.fig08
    ),
    FigureSpec(
        "fig09a_gamma_vs_Phi.png",
        "gamma against Phi with the handling line of minima and Pareto front.",
        handling.fig09a,
    ),
    FigureSpec(
        "fig09b_handling_alternatives.png",
        "A handling point 1 and its alternatives.",
        handling.fig09b,
    ),
    FigureSpec(
        "fig10a_handling_effect_eps3.png",
        "Handling lines of minima for several eps3.",
        handling.fig10a,
    ),
    FigureSpec(
        "fig10b_handling_effect_eps1.png",
        "Handling lines of minima for several eps1.",
        handling.fig10b,
    ),
    FigureSpec(
        "fig11_handling_points.png",
        "eta(r) and step holding force of handling points 1-3.",
        handling.fig11,
    ),
    FigureSpec(
        "fig12a_ride_handling_crossing.png",
        "Ride and handling lines of minima in (eps2, eps4) and their crossing.",
        combined.fig12a,
    ),
    FigureSpec(
        "fig12a2_optimum_tau.png",
        "tau(r) and u(r) at the ride-and-handling optimum and its alternatives.",
        combined.fig12a_tau,
    ),
    FigureSpec(
        "fig12b_optimum_locus.png",
        "Locus of the ride-and-handling optimum against eps3.",
        combined.fig12b,
    ),
    FigureSpec(
        "fig13_step_zs_force.png",
        "Step responses z_s and holding force at the Fig. 12 points.",
        combined.fig13,
    ),
    FigureSpec(
        "fig14_step_acceleration.png",
        "Step sprung-mass acceleration at the Fig. 12 points.",
        combined.fig14,
    ),
)
"""Every figure `make_figures` writes, in order."""
