"""A fused closed loop: plant and neural controller in one block.

``ct.interconnect`` evaluates the controller's output function about three
times per right-hand-side call (python-control resolves the static signals
by iteration, the first pass with zero inputs) plus its update once, so the
law runs four times per step. The fused system computes it once.
:func:`~adaptive_nn_control.simulate` with ``engine="compiled"`` goes
further: the whole loop in compiled code. Its
behaviour is that of :func:`~adaptive_nn_control.closed_loop`: same states,
inputs, outputs and params.
"""

import control as ct
import numpy as np

from ..law.controller import NeuralSMCController

__all__ = ["fused_closed_loop"]


def fused_closed_loop(plant, ctrl, name=None):
    """One :class:`control.NonlinearIOSystem` for ``plant`` driven by ``ctrl``.

    Parameters
    ----------
    plant : NonlinearIOSystem
        A full-state plant without an output function (outputs = states),
        e.g. from :func:`control_affine_plant`.
    ctrl : NeuralSMCController
        Built for this plant.
    name : str, optional

    Returns
    -------
    NonlinearIOSystem
        States: the plant's, then the controller's (labels as in the
        interconnected loop, ``<sys>_<state>``). Inputs ``xd[i]``,
        ``xd_dot[i]``. Outputs: the plant's outputs, then the controller's.
        Params: the plant's and the controller's, merged.

    Examples
    --------
    >>> import adaptive_nn_control as anc
    >>> ex = anc.paper_example(T=1.0)
    >>> fused = fused_closed_loop(ex.plant, ex.ctrl)
    >>> fused.nstates == ex.clsys.nstates, fused.output_labels == ex.clsys.output_labels
    (True, True)
    """
    if not isinstance(ctrl, NeuralSMCController):
        raise TypeError(f"ctrl: expected a NeuralSMCController; received {type(ctrl).__name__}")
    if not isinstance(plant, ct.NonlinearIOSystem):
        raise TypeError(f"plant: expected a control.NonlinearIOSystem; received "
                        f"{type(plant).__name__}")
    if list(plant.output_labels) != ctrl.plant_outputs or \
            list(plant.input_labels) != ctrl.control_labels:
        raise ValueError("plant: its signal labels differ from those the controller was "
                         f"built for ({ctrl.plant_outputs} -> {ctrl.control_labels})")
    if plant.nstates != plant.noutputs:
        raise ValueError("plant: expected outputs equal to the states (outfcn=None)")
    n = plant.nstates
    law = ctrl.law
    plant_upd = plant.updfcn
    plant_params = dict(plant.params)
    ctrl_params = dict(ctrl.params)

    def updfcn(t, x, u, params):
        xp, xc = x[:n], x[n:]
        dxc, y = law.step(xc, xp, u[:n], u[n:], params)          # the law, once
        out = np.empty(x.shape[0])
        out[:n] = plant_upd(t, xp, y[:n], params)
        out[n:] = dxc
        return out

    def outfcn(t, x, u, params):
        xp, xc = x[:n], x[n:]
        return np.concatenate([xp, law.step(xc, xp, u[:n], u[n:], params)[1]])

    delim = ct.config.defaults["iosys.state_name_delim"]     # as ct.interconnect names them
    states = [f"{plant.name}{delim}{s}" for s in plant.state_labels] + \
        [f"{ctrl.name}{delim}{s}" for s in ctrl.state_labels]
    outputs = list(plant.output_labels) + list(ctrl.output_labels)
    inputs = ctrl.ref_labels + ctrl.ref_dot_labels
    return ct.nlsys(updfcn, outfcn, inputs=inputs, outputs=outputs, states=states,
                    params={**plant_params, **ctrl_params},
                    name=name or f"{ctrl.name}_fused", dt=0)
