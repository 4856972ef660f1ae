"""The law's ablations: the neural controller with a part taken out, to show what each part does.

:func:`fixed_smc_baseline` freezes the model at the networks' priors and
the bounds psi at given values (a fixed-gain sliding-mode controller on a
fixed model); :func:`neural_no_sliding_baseline` drops the sliding term
(the certainty-equivalent control alone). Both are built from a
:class:`~adaptive_nn_control.NeuralSMCController` and keep its bounds,
pairing and signals, so they stand beside it in any comparison.
"""

import numpy as np

from .._checks import real_array

from .controller import NeuralSMCController

__all__ = ["fixed_smc_baseline", "neural_no_sliding_baseline"]


def fixed_smc_baseline(neural, psi, name="fixed_smc", sliding=None):
    """Ablation: the neural controller's law with no learning and fixed bounds.

    The certainty-equivalent model is frozen at the networks' priors (they
    become the nominal model ``f0``, ``G0``, with no weight states), and psi
    is held at the given fixed bounds (``gamma_psi = 0``, ``psi0 = psi``):
    a sliding-mode controller with fixed gains on a fixed model. Same law,
    same bounds and pairing, no adaptation; only the eta and psi states.

    Parameters
    ----------
    neural : NeuralSMCController
        The controller to ablate.
    psi : float or array_like (n, n+1)
        Fixed reconstruction-error bounds (they should cover the error of the
        frozen model for the sliding term to dominate it).
    """
    if not isinstance(neural, NeuralSMCController):
        raise TypeError(f"neural: expected a NeuralSMCController; received "
                        f"{type(neural).__name__}")
    n = neural.law.n
    psi_arr = real_array(psi, "psi", f"a number or an ({n}, {n + 1}) array of bounds")
    try:
        np.broadcast_to(psi_arr, (n, n + 1))
    except ValueError:
        raise ValueError(f"psi: expected a number or shape ({n}, {n + 1}) (row j, channel "
                         f"m); received shape {psi_arr.shape}") from None
    if not np.all(np.isfinite(psi_arr)):
        raise ValueError("psi: expected finite bounds")
    if np.any(psi_arr < 0):
        raise ValueError(f"psi: expected bounds >= 0; received min {psi_arr.min():g}")
    prior = neural.initial_state()
    f0, G0 = _PriorEstimate(neural, prior, 0), _PriorEstimate(neural, prior, 1)
    law = neural.law
    pre = law.prefix
    return NeuralSMCController(
        neural.plant, None, None, law.G_lower, law.G_upper, c=neural.params[pre + "c"],
        k=neural.params[pre + "k"],
        eps=neural.params[pre + "eps"], sigma=neural.params[pre + "sigma"], gamma_psi=0.0,
        psi0=psi, delta=neural.params[pre + "delta"], pairing=neural.pairing,
        sliding=law.sliding if sliding is None else sliding, f0=f0, G0=G0,
        diagnostics=neural.diagnostics, name=name)


class _PriorEstimate:
    """``f_hat(x)`` (``which = 0``) or ``G_hat(x)`` (1) of a controller at its prior weights."""

    def __init__(self, neural, prior, which):
        self.neural, self.prior, self.which = neural, prior, which

    def __call__(self, x):
        return self.neural.estimates(x, self.prior, clip=False)[self.which]


def neural_no_sliding_baseline(neural, name="neural_no_sliding"):
    """Ablation: the neural certainty-equivalent control without its sliding term."""
    return _rebuild(neural, name, sliding="off")


def _rebuild(neural, name, **changes):
    if not isinstance(neural, NeuralSMCController):
        raise TypeError(f"neural: expected a NeuralSMCController; received "
                        f"{type(neural).__name__}")
    law = neural.law
    f_nets, G_nets = neural.networks_with_weights(law.theta0)
    pre = law.prefix
    kw = dict(c=neural.params[pre + "c"], k=neural.params[pre + "k"], eps=neural.params[pre + "eps"],
              sigma=neural.params[pre + "sigma"], gamma_psi=neural.params[pre + "gamma_psi"],
              psi0=neural.params[pre + "psi0"], delta=neural.params[pre + "delta"],
              pairing=neural.pairing, sliding=law.sliding, f0=law.f0, G0=law.G0,
              projection=law.proj_lo is not None, diagnostics=neural.diagnostics)
    kw.update(changes)
    return NeuralSMCController(neural.plant, f_nets, G_nets, law.G_lower, law.G_upper,
                               name=name, **kw)
