"""The controllers put beside the neural law, each built from the designer's model.

``feedforward`` (the model's equilibrium input), ``lqr`` (LQR with integral
action, and gain-scheduled LQR), ``computed_torque`` (for mechanical plants).
They know nothing of the law (an import-linter contract holds it); the law's
own ablations (fixed-gain SMC, no sliding term) are in
:mod:`adaptive_nn_control.law.ablations`.
"""

from .computed_torque import computed_torque_baseline
from .feedforward import model_feedforward
from .lqr import gainsched_lqr_baseline, lqr_baseline

__all__ = ["computed_torque_baseline", "model_feedforward", "gainsched_lqr_baseline",
           "lqr_baseline"]
