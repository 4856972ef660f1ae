"""References: the signals a loop is asked to follow.

``analytic`` (sinusoids with their exact derivatives), ``filters`` (command
filters, python-control blocks that smooth a command into ``xd``,
``xd_dot``), ``sampled`` (any functions of time sampled, with derivatives,
onto a time grid for ``input_output_response``).
"""

from .filters import (Sinusoid, command_filter, command_filter_initial_state,  # split next
                      sample_reference, sinusoid)

__all__ = ["Sinusoid", "sinusoid", "command_filter", "command_filter_initial_state",
           "sample_reference"]
