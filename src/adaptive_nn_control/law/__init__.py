"""The method: networks, sliding gains, the compiled law, the controller block, the UUB numbers.

``networks`` (the linear-in-the-parameters networks (7)), ``gains``
(pairing, comparison matrix, M-matrix condition, the sliding term),
``build`` (a controller specification compiled into the kernel's arrays),
with ``layout`` (each network's inputs, features and slice of theta, the
controller state's slices) and ``params`` (the tunables and their parser),
``features`` (the shipped bases, compiled), ``kernel`` (the law itself,
compiled), ``controller`` (the python-control block), with
``block_checks`` (its arguments, timebase and signal labels checked) and
``block_state`` (its state read out of a loop), ``loops`` (the closed
loops built and started), ``weights_io`` (learned weights saved and
loaded), ``ablations`` (the law with its learning or its sliding term
taken out), ``bounds`` (bounds on G over a box, the model error the
M-matrix condition tolerates), ``truth_fit`` (theta*, psi* on a known
truth) and ``analysis`` (the Lyapunov function, the ultimate bound
(29)-(30)).
"""

from .analysis import UUBBound, uub_bound
from .truth_fit import best_weights
from .controller import ANTI_WINDUP_RULES, NeuralSMCController
from .gains import KAPPA, comparison_matrix, find_pairing, m_matrix_margin, sliding_control
from .loops import (check_in_domain, closed_loop, closed_loop_initial_state,
                    create_neural_smc_iosystem)
from .networks import Network, fit_weights

__all__ = ["UUBBound", "best_weights", "uub_bound", "ANTI_WINDUP_RULES", "NeuralSMCController",
           "check_in_domain", "closed_loop", "closed_loop_initial_state",
           "create_neural_smc_iosystem", "KAPPA", "comparison_matrix", "find_pairing",
           "m_matrix_margin", "sliding_control", "Network", "fit_weights"]
