"""Deterministic road profiles z(t) for the nonlinear model (docs/model.md §7)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import equinox as eqx
import jax.numpy as jnp
import numpy as np

from .._validate import check_positive, is_traced


class Harmonic(eqx.Module):
    """Harmonic road ``z(t) = amplitude sin(2 pi frequency t)``.

    Parameters
    ----------
    amplitude : float or array
        Z, m.
    frequency : float or array
        f, Hz.

    Examples
    --------
    >>> from jaxsusp.nonlinear import Harmonic
    >>> float(Harmonic(2e-3, 1.0)(0.25))
    0.002
    """

    amplitude: Any
    frequency: Any

    def __call__(self, t):
        return self.amplitude * jnp.sin(2.0 * jnp.pi * self.frequency * t)

    def scale(self):
        """The length scale of the states, m: |Z|."""
        return jnp.abs(self.amplitude)


class Step(eqx.Module):
    """Road step of ``height`` (m) at t = 0, or a C² smooth ramp over ``rise_time`` s.

    The ramp is ``height (10 s³ - 15 s⁴ + 6 s⁵)``, ``s = t / rise_time`` in [0, 1];
    z = 0 for t < 0. A jump (``rise_time`` 0) is ``height`` from t = 0 on (z(0) = height),
    so a simulation from t = 0 sees a constant road.

    Parameters
    ----------
    height : float or array
        Step height, m.
    rise_time : float or array
        Ramp duration, s (0 for a jump).

    Examples
    --------
    >>> from jaxsusp.nonlinear import Step
    >>> float(Step(0.01, 0.02)(0.01))
    0.005
    """

    height: Any
    rise_time: Any = 0.0

    def __call__(self, t):
        tr = jnp.where(self.rise_time > 0, self.rise_time, 1.0)
        s = jnp.clip(t / tr, 0.0, 1.0)
        ramp = s**3 * (10.0 - 15.0 * s + 6.0 * s**2)
        shape = jnp.where(self.rise_time > 0, ramp, 1.0)
        return jnp.where(t >= 0, self.height * shape, 0.0)

    def scale(self):
        """The length scale of the states, m: |height|."""
        return jnp.abs(self.height)


class RoadFunction(eqx.Module):
    """Any road profile ``z(t)`` (m) given as a JAX-traceable function of time (s).

    Parameters
    ----------
    fn : callable
        ``z(t)``, m, of a scalar time t in s.
    length : float
        Length scale of the states, m (default 1 mm).

    Examples
    --------
    >>> from jaxsusp.nonlinear import RoadFunction
    >>> float(RoadFunction(lambda t: 1e-3 * t)(2.0))
    0.002
    """

    fn: Callable = eqx.field(static=True)
    length: float = 1e-3

    def __call__(self, t):
        return self.fn(t)

    def scale(self):
        """The length scale of the states, m."""
        return jnp.asarray(self.length)


def harmonic(amplitude, frequency) -> Harmonic:
    """A harmonic road ``z = Z sin(2 pi f t)``.

    Parameters
    ----------
    amplitude : float or array
        Z, m (finite).
    frequency : float or array
        f, Hz (> 0).

    Returns
    -------
    Harmonic

    Raises
    ------
    ValueError
        If the amplitude is not finite or the frequency not > 0.

    Examples
    --------
    >>> from jaxsusp.nonlinear import harmonic
    >>> float(harmonic(2e-3, 1.5).frequency)
    1.5
    """
    if not is_traced(amplitude) and not np.all(np.isfinite(np.asarray(amplitude, float))):
        raise ValueError(f"amplitude must be finite (m); got {amplitude!r}")
    check_positive("frequency (Hz)", frequency)
    return Harmonic(jnp.asarray(amplitude, float), jnp.asarray(frequency, float))


def step(height, rise_time=0.0) -> Step:
    """A road step of ``height`` at t = 0, smoothly ramped over ``rise_time``.

    Parameters
    ----------
    height : float or array
        Step height, m (finite).
    rise_time : float or array
        Ramp duration, s (>= 0).

    Returns
    -------
    Step

    Raises
    ------
    ValueError
        If height is not finite or rise_time is negative.

    Examples
    --------
    >>> from jaxsusp.nonlinear import step
    >>> float(step(0.01, rise_time=0.02).height)
    0.01
    """
    if not is_traced(height) and not np.all(np.isfinite(np.asarray(height, float))):
        raise ValueError(f"height must be finite (m); got {height!r}")
    if not is_traced(rise_time) and np.any(np.asarray(rise_time, float) < 0):
        raise ValueError(f"rise_time must be >= 0 s (allowed range [0, inf)); got {rise_time!r}")
    return Step(jnp.asarray(height, float), jnp.asarray(rise_time, float))


def _as_road(road):
    if isinstance(road, (Harmonic, Step, RoadFunction)):
        return road
    if callable(road):
        return RoadFunction(road)
    raise TypeError(f"road must be a Harmonic, Step, RoadFunction or a function z(t); got {road!r}")
