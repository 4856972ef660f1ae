r"""References: the signals a loop is asked to follow.

The controller block takes the desired trajectory ``xd[i]`` and its
derivative ``xd_dot[i]`` (i = 0..n-1) as inputs. This room holds three ways
to produce them, one module each:

- ``analytic``: :func:`sinusoid` builds vector sinusoids with their exact
  derivatives; :class:`Sinusoid` is the same reference as an object (it
  pickles, and gives the second derivative a mechanical plant needs).
- ``filters``: :func:`command_filter`, a python-control block of n decoupled
  second-order filters

  .. math::
      \ddot x_{d,i} = \omega_i^2 (r_i - x_{d,i}) - 2 \zeta_i \omega_i \dot x_{d,i}

  that turns arbitrary (e.g. step) commands ``r[i]`` into a smooth
  ``xd[i]`` and its exact derivative ``xd_dot[i]``. Wire it in front of the
  controller with :func:`control.interconnect`; the signal names match.
  :func:`command_filter_initial_state` gives its initial state.
- ``sampled``: :func:`sample_reference` samples any functions of time and
  their derivatives onto a time grid, stacked ``[xd; xd_dot]``, ready as the
  input array ``U`` of :func:`control.input_output_response` (which
  interpolates ``U`` linearly between time points).

``_args`` holds the argument checks they share.
"""

from .analytic import Sinusoid, sinusoid
from .filters import command_filter, command_filter_initial_state
from .sampled import sample_reference

__all__ = ["Sinusoid", "sinusoid", "command_filter", "command_filter_initial_state",
           "sample_reference"]
