"""The closed loops of a controller block: built, started, checked against the domain.

:func:`closed_loop` connects a plant and a controller block (a
:class:`~adaptive_nn_control.NeuralSMCController` or any block with the
same signals) by signal name; :func:`create_neural_smc_iosystem` builds the
controller and its loop at once; :func:`closed_loop_initial_state` gives a
loop's initial state (the plant's x0 and every controller's priors), after
:func:`check_in_domain` has checked that x0 lies where the networks have
learned something.
"""

import control as ct
import numpy as np

from .._checks import real_vector, string_keys
from .block_checks import check_plant_outputs_are_states, check_signal_clashes, check_timebase
from .controller import NeuralSMCController

__all__ = ["create_neural_smc_iosystem", "closed_loop", "closed_loop_initial_state",
           "check_in_domain"]


def _check_plant_for_builder(plant):
    if not isinstance(plant, ct.NonlinearIOSystem):
        raise TypeError(f"plant: expected a control.NonlinearIOSystem; received "
                        f"{type(plant).__name__}")


def create_neural_smc_iosystem(plant, f_nets=None, G_nets=None, G_lower=None,
                               G_upper=None, *, name="nsmc", clsys_name=None, **kwargs):
    """Build the neural sliding-mode controller and its closed loop with ``plant``.

    In the manner of :func:`control.create_statefbk_iosystem`: returns the
    controller block and a ready closed loop, connected by signal name.

    Parameters
    ----------
    plant : NonlinearIOSystem
        Full-state, square plant.
    f_nets, G_nets, G_lower, G_upper, **kwargs
        As for :class:`NeuralSMCController`.
    name : str
        Controller name (and params prefix).
    clsys_name : str, optional
        Name of the closed loop.

    Returns
    -------
    ctrl : NeuralSMCController
    clsys : InterconnectedSystem
        Inputs: ``xd[i]`` then ``xd_dot[i]``. Outputs: the plant's outputs,
        then the controller's (``u[k]`` and the diagnostics). States: the
        plant's, then the controller's (see :func:`closed_loop_initial_state`).

    Examples
    --------
    >>> import numpy as np, control as ct
    >>> from adaptive_nn_control import control_affine_plant, create_neural_smc_iosystem
    >>> plant = control_affine_plant(lambda x: -x, lambda x: np.eye(1), n=1)
    >>> ctrl, clsys = create_neural_smc_iosystem(plant, G_lower=[[0.5]], G_upper=[[2.0]])
    >>> clsys.input_labels
    ['xd[0]', 'xd_dot[0]']
    """
    _check_plant_for_builder(plant)
    ctrl = NeuralSMCController(plant, f_nets, G_nets, G_lower, G_upper, name=name, **kwargs)
    return ctrl, closed_loop(plant, ctrl, name=clsys_name)


def closed_loop(plant, ctrl, name=None):
    """Connect ``plant`` and a controller block by signal name.

    ``ctrl`` is a :class:`NeuralSMCController` or any block with the same
    signals (the plant's outputs, ``xd[i]`` and ``xd_dot[i]`` in, or for a
    mechanical plant ``qd[i]``, ``qd_dot[i]`` and ``qd_ddot[i]``; the plant's
    input labels first out), such as the baselines.

    Inputs of the result: ``xd[i]`` then ``xd_dot[i]``; outputs: the plant's
    outputs then the controller's.
    """
    _check_plant_for_builder(plant)
    if not isinstance(ctrl, ct.NonlinearIOSystem):
        raise TypeError(f"ctrl: expected a NeuralSMCController or another control block; "
                        f"received {type(ctrl).__name__}")
    if isinstance(ctrl, NeuralSMCController):
        if (list(plant.output_labels) != ctrl.plant_outputs
                or list(plant.input_labels) != ctrl.control_labels):
            raise ValueError(
                "plant: its signal labels differ from those the controller was built for "
                f"({ctrl.plant_outputs} -> {ctrl.control_labels}); received "
                f"{list(plant.output_labels)} -> {list(plant.input_labels)}")
        refs = ctrl.external_labels
    else:
        n = plant.ninputs
        if getattr(plant, "order", 1) == 2:          # a mechanical plant's reference
            refs = ([f"qd[{i}]" for i in range(n)] + [f"qd_dot[{i}]" for i in range(n)]
                    + [f"qd_ddot[{i}]" for i in range(n)])
        else:
            refs = [f"xd[{i}]" for i in range(n)] + [f"xd_dot[{i}]" for i in range(n)]
        check_plant_outputs_are_states(plant)
        check_signal_clashes(plant, ctrl.name, ctrl.output_labels, refs)
        # python-control connects by name and only warns of what is left unconnected: a
        # block built on a model with other labels would leave the plant undriven (u = 0)
        undriven = [lab for lab in plant.input_labels if lab not in ctrl.output_labels]
        stray = [lab for lab in ctrl.input_labels
                 if lab not in plant.output_labels and lab not in refs]
        if undriven or stray:
            raise ValueError(
                f"ctrl: expected a block whose outputs drive plant {plant.name!r}'s inputs "
                f"{list(plant.input_labels)} and whose inputs are its outputs and the "
                f"references {refs}; {ctrl.name!r} "
                + (f"has no output {undriven}" if undriven else "")
                + (" and " if undriven and stray else "")
                + (f"has inputs {stray} that nothing drives" if stray else "")
                + " (build it on a model with the plant's signal labels)")
    check_timebase(plant, ctrl.dt, "ctrl", block=ctrl.name)
    outs = list(plant.output_labels) + list(ctrl.output_labels)
    return ct.interconnect([plant, ctrl], inplist=refs, inputs=refs,
                           outlist=outs, outputs=outs,
                           name=name or f"{ctrl.name}_loop")


def closed_loop_initial_state(clsys, plant_x0, params=None):
    """Initial state of a closed loop: the plant's x0 and every controller's priors.

    Parameters
    ----------
    clsys : InterconnectedSystem
        A closed loop containing one plant-like block (the only block with
        states that does not know its own initial state) and any number of
        controllers that do: every :class:`NeuralSMCController` (its priors),
        the LQR baselines (their integrators at zero), and any block with a
        method ``initial_state(params=None)`` returning its state.
    plant_x0 : array_like
        Initial state of the plant.
    params : dict, optional
        Parameter overrides (e.g. ``{'nsmc_psi0': 0.1}``), applied to the
        controllers' initial psi.

    Returns
    -------
    X0 : ndarray, shape (clsys.nstates,)
    """
    if not hasattr(clsys, "syslist"):
        raise TypeError("clsys: expected an interconnected system (from ct.interconnect "
                        f"or create_neural_smc_iosystem); received {type(clsys).__name__}")
    if params is not None:
        if not isinstance(params, dict):
            raise TypeError(f"params: expected a dict; received {type(params).__name__}")
        string_keys(params)
    parts = []
    plant_done = False
    try:
        x0 = np.atleast_1d(np.asarray(plant_x0, dtype=float))
    except (TypeError, ValueError):
        raise TypeError(f"plant_x0: expected the plant's initial state (numbers); received "
                        f"{plant_x0!r}") from None
    for sys in clsys.syslist:
        if isinstance(sys, NeuralSMCController):
            parts.append(sys.initial_state(params))
        elif sys.nstates == 0:
            continue
        elif callable(getattr(sys, "initial_state", None)):
            parts.append(_own_initial_state(sys, params))
        else:
            if plant_done:
                raise ValueError("clsys: more than one block with states that does not "
                                 "know its initial state (no initial_state method); build X0 "
                                 "by hand")
            if x0.shape != (sys.nstates,):
                raise ValueError(f"plant_x0: expected shape ({sys.nstates},) for block "
                                 f"{sys.name!r}; received {x0.shape}")
            if not np.all(np.isfinite(x0)):
                raise ValueError(f"plant_x0: expected finite values; received {x0.tolist()}")
            parts.append(x0)
            plant_done = True
    if not plant_done:
        raise ValueError("clsys: found no plant block with states")
    for sys in clsys.syslist:
        if isinstance(sys, NeuralSMCController) and sys.plant.nstates == x0.size:
            check_in_domain(sys, x0, "plant_x0")
    return np.concatenate(parts)


def _own_initial_state(block, params):
    """``block.initial_state(params)``, checked: its state as ``block.nstates`` finite reals."""
    where = f"clsys: block {block.name!r}'s initial_state(params)"
    try:
        value = block.initial_state(params)
    except Exception as exc:            # noqa: BLE001 - a user's block: say which one
        raise ValueError(f"{where} failed: {type(exc).__name__}: {exc}") from exc
    try:
        x = np.asarray(value)
        ok = x.dtype.kind in "fiu" and x.shape == (block.nstates,)
        x = x.astype(float) if ok else x
    except Exception:                   # noqa: BLE001 - ragged, or objects
        ok = False
    if not ok or not np.all(np.isfinite(x)):
        raise ValueError(f"{where} returned {value!r}; expected {block.nstates} finite real "
                         "numbers")
    return x


def check_in_domain(ctrl, x, argname="x0"):
    """Raise ``ValueError`` if plant state ``x`` lies outside ``ctrl``'s networks' domains.

    The networks are local: outside their bases' domain they have nothing
    learned and no guarantee, so a run must start inside it.
    """
    law = ctrl.law
    x = real_vector(x, law.nx, argname, "a plant state", "one value per plant state")
    bad = np.flatnonzero((x < law.domain_lower) | (x > law.domain_upper))
    if bad.size:
        i = int(bad[0])
        raise ValueError(
            f"{argname}: the initial state lies outside the networks' domain in state "
            f"{ctrl.plant_outputs[i]!r}: expected a value in [{law.domain_lower[i]:g}, "
            f"{law.domain_upper[i]:g}], received {x[i]:g}; the local networks have "
            "learned nothing there (widen the bases' domain or start inside it)")
