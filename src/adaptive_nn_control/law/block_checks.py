"""The checks a controller block passes before python-control builds and wires it.

What :class:`~adaptive_nn_control.NeuralSMCController` is built from and
connected to: the plant's contract (its outputs are its states), the
timebase of plant and block, the signal labels (python-control connects
by name, so a clash would rewire a loop), the actuator limits, and the
constructor's arguments (:func:`check_block_arguments`). The loop
builders (:mod:`~adaptive_nn_control.law.loops`) and the fused loop use
the same checks.
"""

import control as ct
import numpy as np

from .._checks import real_array, sample_period
from .build import check_order

__all__ = ["check_block_arguments", "check_timebase", "check_plant_outputs_are_states",
           "check_signal_clashes"]


def _check_u_max(u_max, n):
    if u_max is None:
        return None
    val = real_array(u_max, "u_max", f"None, a number or an array of {n} numbers")
    try:
        val = np.broadcast_to(val, (n,)).copy()
    except ValueError:
        raise ValueError(f"u_max: expected a scalar or shape ({n},); received shape "
                         f"{val.shape}") from None
    if not (np.all(np.isfinite(val)) and np.all(val > 0)):
        raise ValueError(f"u_max: expected finite limits > 0; received {val.tolist()}")
    val.setflags(write=False)
    return val


def _timebase(dt):
    """A timebase in words; a period in full (0.1 and 0.3 / 3 are different periods)."""
    return "continuous" if not dt else f"sampled at dt = {float(dt)!r} s"


def check_timebase(plant, dt, argname, block=None):
    """Refuse a plant whose timebase is not ``dt``, naming ``argname`` and the cure.

    python-control refuses to interconnect blocks of different timebases,
    with a message that names neither; here the mix is caught where it is
    made. A continuous plant with a sampled controller is sampled with
    :func:`~adaptive_nn_control.sampled_plant`.
    """
    pdt = plant.dt
    if pdt is True or pdt is None or (pdt or 0) != (dt or 0):
        who = f"controller {block!r}" if block else "the controller"
        cure = (f"; sample the plant at the same period: sampled_plant(plant, {float(dt)!r})"
                if dt and not pdt else
                "; build the controller with the plant's dt" if pdt else "")
        raise ValueError(f"{argname}: {who} is {_timebase(dt)}, but plant {plant.name!r} is "
                         f"{_timebase(pdt) if pdt not in (True, None) else f'dt = {pdt!r}'}; "
                         f"python-control cannot connect them{cure}")


def check_plant_outputs_are_states(plant, argname="plant"):
    """The plant contract: its outputs are its states, in order (``y = x``).

    The law reads the plant's outputs as its state x; a plant with another
    output map would be controlled on the wrong signal (and the
    interconnected and the fused loops would disagree), so it is refused.
    """
    outfcn = getattr(plant, "outfcn", None)
    if plant.noutputs != plant.nstates or outfcn is not None:
        what = ("an output function" if outfcn is not None else
                f"{plant.noutputs} outputs for {plant.nstates} states")
        raise ValueError(
            f"{argname}: expected a plant whose outputs are its states (y = x, as "
            f"control_affine_plant makes it); {plant.name!r} has {what}. Put a sensor "
            "or observer outside the loop, or build the plant with outputs = states")


def check_signal_clashes(plant, ctrl_name, ctrl_outputs, ref_labels):
    """Refuse any label clash that would rewire a closed loop by name, naming both sides.

    python-control connects signals by name: a plant input named like a
    diagnostic output (``s[0]``) would be driven by it, a reference named
    like a plant input (``ref='u'``) would close an algebraic loop, and a
    block named like the other makes the connection ambiguous.
    """
    if plant.name == ctrl_name:
        raise ValueError(f"name: the controller and the plant are both named {ctrl_name!r}; "
                         "python-control tells blocks apart by name (choose another name)")
    controls = list(plant.input_labels)
    sides = [(f"plant {plant.name!r} state", [str(s) for s in plant.state_labels]),
             (f"plant {plant.name!r} input", controls),
             (f"plant {plant.name!r} output", list(plant.output_labels)),
             (f"controller {ctrl_name!r} reference input", list(ref_labels)),
             (f"controller {ctrl_name!r} output", list(ctrl_outputs)[len(controls):])]
    seen = {}
    for side, labels in sides:
        for lab in labels:
            other = seen.get(lab)
            if other is not None and other != side and not (      # its outputs = its states
                    other == sides[0][0] and side == sides[2][0]):
                raise ValueError(
                    f"signals: {side} {lab!r} clashes with {other} {lab!r}; python-control "
                    "would connect them by name (rename one: the plant's labels, the "
                    "controller's name or ref=...)")
            seen.setdefault(lab, side)


def check_block_arguments(plant, G_lower, G_upper, name, ref, dt, u_max, order, Lambda):
    """The constructor's arguments checked: ``(order, n, ref, prefix, dt, u_max)``.

    The plant (a square full-state plant, or a mechanical one for order 2,
    with outputs = states), the bounds on G given, the name and the
    reference prefix, the sample period and its match with the plant's,
    and the actuator limits, in this order; see
    :class:`~adaptive_nn_control.NeuralSMCController` for each.
    """
    if not isinstance(plant, ct.NonlinearIOSystem):
        raise TypeError(f"plant: expected a control.NonlinearIOSystem; received "
                        f"{type(plant).__name__}")
    order = check_order(getattr(plant, "order", 1) if order is None else order, Lambda)
    n = plant.ninputs
    if order == 1 and not (plant.nstates == n and plant.noutputs == n and n >= 1):
        raise ValueError(
            "plant: expected a square full-state plant (n states, n inputs, "
            f"n outputs = states); received {plant.nstates} states, "
            f"{plant.ninputs} inputs, {plant.noutputs} outputs")
    if order == 2 and not (plant.nstates == 2 * n and plant.noutputs == 2 * n and n >= 1):
        raise ValueError(
            "plant: expected a mechanical plant (2 n states q, qdot, n inputs, "
            f"outputs = states); received {plant.nstates} states, {plant.ninputs} "
            f"inputs, {plant.noutputs} outputs (as many inputs as positions are needed)")
    check_plant_outputs_are_states(plant)
    if ref is None:
        ref = "xd" if order == 1 else "qd"
    if G_lower is None or G_upper is None:
        raise ValueError("G_lower, G_upper: known bounds on G are required "
                         "(the sliding gains and the bounded estimates need them)")
    if not isinstance(name, str) or not name.isidentifier():
        raise ValueError(f"name: expected an identifier-like string; received {name!r}")
    if not isinstance(ref, str) or not ref.isidentifier():
        raise ValueError(f"ref: expected an identifier-like string; received {ref!r}")
    prefix = name + "_"
    dt = sample_period(dt, "dt")
    check_timebase(plant, dt, "dt")
    u_max = _check_u_max(u_max, n)
    return order, n, ref, prefix, dt, u_max
