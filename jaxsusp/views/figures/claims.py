"""The paper's numeric claims beside what jaxsusp computes for the same comparison."""

from __future__ import annotations

import time
from typing import NamedTuple

import jax.numpy as jnp
import numpy as np

from ... import optimise
from ._studies import HANDLING, HANDLING_POINT1, RIDE, RIDE_POINT1, fmt


class Claim(NamedTuple):
    """One row of the claims table.

    Examples
    --------
    >>> Claim("a claim", "1 %", "1.0 %", "how").paper
    '1 %'
    """

    claim: str
    """What is claimed."""
    paper: str
    """The paper's number."""
    jaxsusp: str
    """What jaxsusp computes."""
    how: str
    """How it was computed."""


def _change(new, ref) -> str:
    pct = 100.0 * (new - ref) / ref
    return f"{-pct:.1f} % lower" if pct < 0 else f"{pct:.1f} % higher"


def _alternative_claims() -> list[Claim]:
    alt_r = optimise.alternatives(RIDE_POINT1, "ride")
    alt_h = optimise.alternatives(HANDLING_POINT1, "handling")
    return [
        Claim(
            "U reduction, point 1 -> point 3 (Table 3)",
            "76 %",
            f"{float(alt_r.value_improvement):.1f} %",
            f"alternatives of point 1 ({fmt(RIDE_POINT1)}): equal Phi, least U",
        ),
        Claim(
            "Phi reduction, point 1 -> point 2 (Table 3)",
            "23 %",
            f"{float(alt_r.Phi_improvement):.1f} %",
            "same point 1: equal U, least Phi",
        ),
        Claim(
            "gamma reduction, point 1 -> point 3 (handling)",
            "(Table 4, not reproducible)",
            f"{float(alt_h.value_improvement):.1f} %",
            f"alternatives of {fmt(HANDLING_POINT1)}, handling",
        ),
    ]


def _conventional_claim(crit, field, label, paper) -> Claim:
    p = RIDE if crit == "ride" else HANDLING
    conv = optimise.conventional_optimum(p["eps1"], p["eps3"], crit)
    front = optimise.pareto_front(p["eps1"], p["eps3"], crit, n=32)
    phi_c, val_c = float(conv.Phi), float(conv.value)
    lv, val = np.asarray(front.Phi), np.asarray(front.value)
    ok = np.asarray(front.converged) & (lv <= phi_c * (1 + 1e-9))
    if ok.any():
        equal = f"{_change(float(val[ok].min()), val_c)} at no larger Phi"
    else:
        equal = f"no air design reaches the conventional Phi = {phi_c:.3g} (least air Phi {float(lv.min()):.3g})"
    line = optimise.minima_line(p["eps1"], p["eps3"], np.array([5.18]), crit)
    v_line, phi_line = float(getattr(line, field)[0]), float(line.Phi[0])
    return Claim(
        f"air vs conventional suspension, {label}",
        paper,
        f"{equal}; on the air line of minima at eps2 = 5.18: {_change(v_line, val_c)} "
        f"with {phi_line / phi_c:.2f}x the wheel travel",
        f"eps1={p['eps1']}, eps3={p['eps3']}: best conventional xi = {float(conv.xi):.3g} "
        f"({field} = {val_c:.3g}, Phi = {phi_c:.3g}) against the air Pareto front and line of minima",
    )


def _timing_claim() -> Claim:
    e2 = jnp.geomspace(1.05, 20.0, 200)
    optimise.minima_line(RIDE["eps1"], RIDE["eps3"], e2, "ride")  # compile
    t0 = time.perf_counter()
    optimise.minima_line(RIDE["eps1"], RIDE["eps3"], e2, "ride").eps4.block_until_ready()
    return Claim(
        "execution time of an optimisation",
        "under 2 s",
        f"{time.perf_counter() - t0:.2f} s",
        "200-point ride line of minima, after compilation, on this 2-core machine",
    )


def paper_claims() -> list[Claim]:
    """The paper's numeric claims next to what the model computes for the same comparison.

    The alternatives of the paper's point 1 (its Table 3), a handling point, the
    air suspension against the best conventional one (docs/model.md §8 and §10)
    and the time of one optimisation.

    Returns
    -------
    list of Claim
        Six rows.

    Examples
    --------
    >>> [c.paper for c in paper_claims()][:2]
    ['76 %', '23 %']
    """
    claims = _alternative_claims()
    for crit, field, label, paper in (
        ("ride", "U", "vibration transmission (U)", "45 % reduction"),
        ("handling", "gamma", "handling (gamma)", "18 % increase"),
    ):
        claims.append(_conventional_claim(crit, field, label, paper))
    claims.append(_timing_claim())
    return claims


def claims_table() -> str:
    """`paper_claims` as a Markdown table (for the README).

    Returns
    -------
    str
        A header row, a rule and one row per claim.

    Examples
    --------
    >>> claims_table().splitlines()[0]
    '| claim | paper | jaxsusp | how |'
    """
    rows = ["| claim | paper | jaxsusp | how |", "|---|---|---|---|"]
    for c in paper_claims():
        rows.append(f"| {c.claim} | {c.paper} | {c.jaxsusp} | {c.how} |")
    return "\n".join(rows)
