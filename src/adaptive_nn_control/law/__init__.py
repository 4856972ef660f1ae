"""The method: networks, sliding gains, the compiled law, the controller block, the UUB numbers.

``networks`` (the linear-in-the-parameters networks (7)), ``gains``
(pairing, comparison matrix, M-matrix condition, the sliding term),
``build`` (a controller specification compiled into the kernel's arrays),
``kernel`` (the law itself, compiled), ``controller`` (the python-control
block and its builders) and ``analysis`` (the ultimate bound (29)-(30)).
"""

from .analysis import UUBBound, best_weights, uub_bound
from .controller import (ANTI_WINDUP_RULES, NeuralSMCController, check_in_domain, closed_loop,
                         closed_loop_initial_state, create_neural_smc_iosystem)
from .gains import KAPPA, comparison_matrix, find_pairing, m_matrix_margin, sliding_control
from .networks import Network, fit_weights

__all__ = ["UUBBound", "best_weights", "uub_bound", "ANTI_WINDUP_RULES", "NeuralSMCController",
           "check_in_domain", "closed_loop", "closed_loop_initial_state",
           "create_neural_smc_iosystem", "KAPPA", "comparison_matrix", "find_pairing",
           "m_matrix_margin", "sliding_control", "Network", "fit_weights"]
