r"""Demo plants with literature defaults, in the style of ControlSystems.jl ``demo_systems``.

Two square control-affine plants ``xdot = f(x) + G(x) u``, each with a
function giving documented elementwise bounds on ``G`` over a stated domain
(the input of :func:`adaptive_nn_control.law.gains.find_pairing`):

- :func:`short_period_plant` / :func:`short_period_bounds`: a 2-state
  aircraft short-period model (angle of attack, pitch rate) with lift loss,
  a stall pitch-up break and two pitch effectors (elevator, canard) whose
  effectiveness falls off past the stall. Domain :data:`SHORT_PERIOD_DOMAIN`.
- :func:`rigid_body_plant` / :func:`rigid_body_bounds`: rigid-body angular
  rates (Euler's equations) with a full inertia matrix, torques as inputs.
  Domain :data:`RIGID_BODY_DOMAIN`.

Keyword arguments carry the literature defaults; bad values raise
:class:`ValueError` naming the argument. :func:`widen_bounds` (from
:mod:`adaptive_nn_control.plants.margins`) is passed on here too.
"""

from ..margins import widen_bounds
from .rigid_body import RIGID_BODY_DOMAIN, WIE_INERTIA, rigid_body_bounds, rigid_body_plant
from .short_period import (SHORT_PERIOD_DEFAULTS, SHORT_PERIOD_DOMAIN, short_period_bounds,
                           short_period_plant)

__all__ = ["RIGID_BODY_DOMAIN", "SHORT_PERIOD_DEFAULTS", "SHORT_PERIOD_DOMAIN", "WIE_INERTIA",
           "rigid_body_bounds", "rigid_body_plant", "short_period_bounds", "short_period_plant",
           "widen_bounds"]
