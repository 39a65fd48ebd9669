"""Smooth time scaling of a path segment: the quintic rest-to-rest profile (paper II-A).

A segment of duration ``T`` [s] is traversed by ``s(t) = q(t / T)`` with
``q(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5``, which rises from 0 to 1 with zero velocity and
zero acceleration at both ends, so consecutive segments meet at rest and the commanded
angular acceleration (hence the desired finger forces of II-D) is continuous.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from knifegrip.errors import ParameterError

QUINTIC_PEAK_VELOCITY: float = 15.0 / 8.0
"""max of dq/dtau over [0, 1], reached at tau = 1/2 [1]."""

QUINTIC_PEAK_ACCELERATION: float = 10.0 / math.sqrt(3.0)
"""max of |d2q/dtau2| over [0, 1], reached at tau = (3 -+ sqrt 3) / 6 [1]."""


def quintic(tau: float) -> tuple[float, float, float]:
    """The quintic profile and its first two derivatives in normalised time.

    Args:
        tau: normalised time t / T [1]; values outside [0, 1] are clamped (at rest).

    Returns:
        (q, dq/dtau, d2q/dtau2) [1, 1, 1].
    """
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2 = tau * tau
    q = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
    dq = 30.0 * t2 * (1.0 + tau * (-2.0 + tau))
    ddq = 60.0 * tau * (1.0 + tau * (-3.0 + 2.0 * tau))
    return q, dq, ddq


def quintic_array(tau: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Vectorised :func:`quintic`: same values element by element, clamped outside [0, 1]."""
    x = np.clip(np.asarray(tau, dtype=float), 0.0, 1.0)
    x2 = x * x
    q = x2 * x * (10.0 + x * (-15.0 + 6.0 * x))
    dq = 30.0 * x2 * (1.0 + x * (-2.0 + x))
    ddq = 60.0 * x * (1.0 + x * (-3.0 + 2.0 * x))
    return q, dq, ddq


def quintic_profile(t: float, duration: float) -> tuple[float, float, float]:
    """The profile of a segment in real time.

    Args:
        t: time since the segment started [s]; clamped to [0, duration].
        duration: segment duration T [s], > 0.

    Returns:
        (s, ds/dt, d2s/dt2) [1, 1/s, 1/s^2].

    Raises:
        ParameterError: if ``duration`` is not a finite positive number.
    """
    if not (math.isfinite(duration) and duration > 0.0):
        raise ParameterError(f"duration must be a finite positive number of seconds, got {duration!r}")
    q, dq, ddq = quintic(t / duration)
    return q, dq / duration, ddq / (duration * duration)
