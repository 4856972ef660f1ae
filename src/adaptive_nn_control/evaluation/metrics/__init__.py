"""Tracking and control metrics for simulated runs, as pure functions.

Every function takes a time grid ``t`` (1-D, strictly increasing, possibly
nonuniform) and signals sampled on it. An error ``e`` may be a scalar signal
of shape ``(T,)`` or a vector signal of shape ``(n, T)``; a vector error is
reduced to its Euclidean norm over rows at each time,
``|e|(t_k) = sqrt(sum_i e_i(t_k)**2)``, so that for ``e = (x - x_d, z - z_d)``
the metrics measure the distance to the reference point. A control ``u`` may
have shape ``(T,)`` or ``(m, T)``. Integrals use the trapezoid rule on the
given grid, so they are exact for signals that are piecewise linear between
samples.

Nothing here plots, prints or simulates. :func:`tracking_metrics` collects
all metrics from arrays and :func:`response_metrics` from a
:class:`control.TimeResponseData`.
"""

from .chattering import chattering_index
from .effort import control_energy, peak_control
from .response import response_metrics
from .tracking import (TrackingMetrics, iae, ise, itae, peak_error, rms_error, settling_time,
                       tracking_metrics)

__all__ = [
    "TrackingMetrics",
    "chattering_index",
    "control_energy",
    "peak_control",
    "iae",
    "ise",
    "itae",
    "peak_error",
    "response_metrics",
    "rms_error",
    "settling_time",
    "tracking_metrics",
]
