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

from ..law.block_checks import check_plant_outputs_are_states
from ..law.controller import NeuralSMCController

__all__ = ["fused_closed_loop", "FusedClosedLoop"]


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
    FusedClosedLoop
        A :class:`control.NonlinearIOSystem`. States: the plant's, then the controller's (labels as in the
        interconnected loop, ``<sys>_<state>``). Inputs ``xd[i]``,
        ``xd_dot[i]`` (and ``adapt`` if the controller has it). Outputs: the plant's outputs, then the controller's.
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
    check_plant_outputs_are_states(plant)
    if plant.dt or ctrl.dt:
        raise ValueError(f"plant: a fused loop is continuous; plant {plant.name!r} has dt = "
                         f"{plant.dt!r} and controller {ctrl.name!r} dt = {ctrl.dt!r} (connect "
                         "a sampled-data loop with closed_loop; simulate runs it compiled)")
    if list(plant.output_labels) != ctrl.plant_outputs or \
            list(plant.input_labels) != ctrl.control_labels:
        raise ValueError("plant: its signal labels differ from those the controller was "
                         f"built for ({ctrl.plant_outputs} -> {ctrl.control_labels})")
    return FusedClosedLoop(plant, ctrl, name)


class FusedClosedLoop(ct.NonlinearIOSystem):
    """The fused loop of :func:`fused_closed_loop`; ``plant`` and ``ctrl`` are its blocks."""

    def __init__(self, plant, ctrl, name=None):
        self.plant = plant
        self.ctrl = ctrl
        delim = ct.config.defaults["iosys.state_name_delim"]   # as ct.interconnect names them
        states = [f"{plant.name}{delim}{s}" for s in plant.state_labels] + \
            [f"{ctrl.name}{delim}{s}" for s in ctrl.state_labels]
        outputs = list(plant.output_labels) + list(ctrl.output_labels)
        inputs = ctrl.external_labels
        super().__init__(self._updfcn, self._outfcn, inputs=inputs, outputs=outputs,
                         states=states, params={**plant.params, **ctrl.params},
                         name=name or f"{ctrl.name}_fused", dt=0)

    def _updfcn(self, t, x, u, params):
        n = self.plant.nstates
        xp, xc = x[:n], x[n:]
        dxc, y = self.ctrl.law.step(xc, xp, u, params)              # the law, once
        out = np.empty(x.shape[0])
        out[:n] = self.plant.updfcn(t, xp, y[:self.plant.ninputs], params)   # u* first
        out[n:] = dxc
        return out

    def _outfcn(self, t, x, u, params):
        n = self.plant.nstates
        xp, xc = x[:n], x[n:]
        return np.concatenate([xp, self.ctrl.law.step(xc, xp, u, params)[1]])
