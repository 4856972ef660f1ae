"""Reading a controller block's state: where it sits in a loop, and what its weights say.

The state of a :class:`~adaptive_nn_control.NeuralSMCController` is
``xc = [eta, theta, psi]``. :func:`controller_state` cuts it out of a
closed loop's state or a response (by its state labels), :func:`own_state`
checks an array as one, and :func:`networks_with_weights` turns its
weights back into networks (a warm start). The block's methods of the
same names call these.
"""

import control as ct
import numpy as np

from .._checks import real_array

__all__ = ["controller_state", "own_state", "networks_with_weights"]


def controller_state(ctrl, X, sys=None):
    """``ctrl``'s state cut out of a closed loop's state or a response.

    See :meth:`~adaptive_nn_control.NeuralSMCController.controller_state`.
    """
    if isinstance(X, ct.TimeResponseData):
        if sys is not None:
            raise TypeError("sys: not needed with a response (its state labels say where "
                            "the controller's states are)")
        labels, X = list(X.state_labels), np.asarray(X.states)
    elif sys is None:
        raise TypeError("sys: expected the system whose state X is (controller_state(X, "
                        "sys)), or pass a response alone (controller_state(resp))")
    else:
        labels = list(getattr(sys, "state_labels", None) or [])
        X = real_array(X, "X", f"a state of {getattr(sys, 'name', 'sys')!r}")
        if X.ndim not in (1, 2) or X.shape[0] != len(labels):
            raise ValueError(f"X: expected shape ({len(labels)},) or ({len(labels)}, T) "
                             f"(a state of {sys.name!r}); received shape {X.shape}")
    delim = ct.config.defaults["iosys.state_name_delim"]
    mine = [f"{ctrl.name}{delim}{lab}" for lab in ctrl.state_labels]
    try:
        start = labels.index(mine[0])
    except ValueError:
        raise ValueError(f"X: no states of controller {ctrl.name!r} in this system or "
                         f"response (looked for {mine[0]!r})") from None
    if labels[start:start + len(mine)] != mine:
        raise ValueError(f"X: the states of controller {ctrl.name!r} are not in order "
                         "in this system")
    return X[start:start + len(mine)]


def own_state(ctrl, xc, argname="xc"):
    """``xc`` checked as ``ctrl``'s state (nstates,) or (nstates, T), or a response."""
    if isinstance(xc, ct.TimeResponseData):
        return ctrl.controller_state(xc)
    arr = real_array(xc, argname, "the controller's state (numbers)")
    if arr.ndim not in (1, 2) or arr.shape[0] != ctrl.nstates:
        hint = (" (a closed loop's state? use ctrl.controller_state(X, clsys), or pass "
                "the response)" if arr.ndim in (1, 2) and arr.shape[0] > ctrl.nstates
                else "")
        raise ValueError(f"{argname}: expected the controller's state, shape "
                         f"({ctrl.nstates},) or ({ctrl.nstates}, T); received shape "
                         f"{arr.shape}{hint}")
    return arr


def networks_with_weights(ctrl, xc):
    """``(f_nets, G_nets)`` like ``ctrl``'s, with the weights of ``xc`` as priors.

    See :meth:`~adaptive_nn_control.NeuralSMCController.networks_with_weights`.
    """
    law = ctrl.law
    if not isinstance(xc, ct.TimeResponseData) and np.shape(xc) == (law.n_theta,):
        theta = real_array(xc, "xc", "a weight vector (numbers)")
    else:
        xc = ctrl._own_state(xc)
        if xc.ndim != 1:
            raise ValueError(f"xc: expected one state ({ctrl.nstates},) or a weight "
                             f"vector ({law.n_theta},); received shape {xc.shape} (take "
                             "one column, e.g. the last: xc[:, -1])")
        theta = xc[law.sl_theta]
    n = ctrl._n
    f_nets = [[] for _ in range(n)]
    G_nets = [[[] for _ in range(n)] for _ in range(n)]
    for d in law.networks:
        net = d["network"].with_(theta0=theta[d["theta"]], name=d["name"])
        if d["channel"] == 0:
            f_nets[d["row"]].append(net)
        else:
            G_nets[d["row"]][d["channel"] - 1].append(net)
    return f_nets, G_nets
