"""Learned weights in and out: save what a controller learned, start another from it.

:func:`export_weights` takes a controller state (or the last state of a
response) and gives each network's weights by name and the bounds psi,
optionally saved as an ``.npz`` file. :func:`with_weights` builds a
controller like the given one whose priors are those weights and bounds,
after checking them against its network names and shapes: the same plant,
bounds, pairing, sliding term, tunables and rates (the current values of
its params), the networks' bases, and the saved weights as theta0 and psi
as psi0. Since sigma-modification leaks theta towards theta0 and psi
towards psi0, the new controller's leakage targets are what was learned.
"""

import os

import control as ct
import numpy as np

__all__ = ["export_weights", "with_weights", "PSI_KEY"]

#: The key of psi in an exported dict or file.
PSI_KEY = "psi"

#: The tunables a rebuilt controller takes from its model's params.
_TUNABLES = ("c", "k", "eps", "sigma", "gamma_psi", "delta")


def _check_ctrl(ctrl):
    # duck-typed (this module does not import the controller, which imports it): a
    # NeuralSMCController is what keeps what it was built from, to be built again
    if not hasattr(ctrl, "_construction"):
        raise TypeError(f"ctrl: expected a NeuralSMCController; received "
                        f"{type(ctrl).__name__}")
    return ctrl


def _one_state(ctrl, xc):
    if isinstance(xc, ct.TimeResponseData):
        state = ctrl.controller_state(xc)[:, -1]
    else:
        state = ctrl._own_state(xc)
    if state.ndim != 1:
        raise ValueError(f"xc: expected one controller state ({ctrl.nstates},) or a response; "
                         f"received shape {state.shape} (take one column, e.g. xc[:, -1])")
    if not np.all(np.isfinite(state)):
        raise ValueError("xc: expected a finite controller state; it holds NaN or inf")
    return state


def export_weights(ctrl, xc, path=None):
    """Each network's weights and psi at controller state ``xc``, by name; saved if ``path``.

    Parameters
    ----------
    ctrl : NeuralSMCController
    xc : array_like or control.TimeResponseData
        One controller state (``ctrl.nstates``,), or a response of a loop
        holding ``ctrl`` (its last state is taken).
    path : str or os.PathLike, optional
        Where to save the dict with :func:`numpy.savez` (``.npz`` is added
        by numpy if missing).

    Returns
    -------
    dict
        ``{network name: weights, shape (k,)}`` for every network, and
        ``'psi'``: shape (n, n+1). New arrays, never views of ``xc``.
    """
    _check_ctrl(ctrl)
    state = _one_state(ctrl, xc)
    out = {name: np.array(ctrl.weights(name, state)) for name in ctrl.network_names}
    out[PSI_KEY] = np.array(ctrl.psi(state))
    if path is not None:
        if not isinstance(path, (str, os.PathLike)):
            raise TypeError(f"path: expected a file path (a str or a path); received "
                            f"{type(path).__name__}")
        np.savez(path, **out)
    return out


def _load(weights):
    if isinstance(weights, (str, os.PathLike)):
        try:
            with np.load(weights, allow_pickle=False) as f:
                return {k: f[k] for k in f.files}
        except (OSError, ValueError) as exc:
            raise ValueError(f"weights: expected an .npz file written by export_weights; "
                             f"could not read {os.fspath(weights)!r} ({exc})") from None
    if isinstance(weights, dict):
        return dict(weights)
    raise TypeError(f"weights: expected the dict of export_weights or the path of its .npz "
                    f"file; received {type(weights).__name__}")


def _checked(ctrl, saved):
    names = ctrl.network_names
    want = set(names) | {PSI_KEY}
    missing, unknown = sorted(want - set(saved)), sorted(set(saved) - want, key=str)
    if missing or unknown:
        raise ValueError(f"weights: expected the networks {names} and {PSI_KEY!r}; missing "
                         f"{missing}, unknown {unknown}")
    n = ctrl.law.n
    theta = np.empty(ctrl.law.n_theta)
    for d in ctrl.law.networks:
        theta[d["theta"]] = _array(saved[d["name"]], d["name"], (d["theta"].stop -
                                                                  d["theta"].start,))
    psi = _array(saved[PSI_KEY], PSI_KEY, (n, n + 1))
    if np.any(psi < 0):
        raise ValueError(f"weights[{PSI_KEY!r}]: expected bounds >= 0; received min "
                         f"{psi.min():g}")
    return theta, psi


def _array(value, key, shape):
    arr = np.asarray(value)
    if arr.dtype.kind not in "iuf":
        raise TypeError(f"weights[{key!r}]: expected real numbers; received dtype {arr.dtype}")
    arr = arr.astype(float)
    if arr.shape != shape:
        raise ValueError(f"weights[{key!r}]: expected shape {shape}; received {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"weights[{key!r}]: expected finite values; it holds NaN or inf")
    return arr


def with_weights(ctrl, weights, name=None):
    """A controller like ``ctrl`` whose priors are saved weights and psi.

    Parameters
    ----------
    ctrl : NeuralSMCController
    weights : dict or str or os.PathLike
        The dict of :func:`export_weights`, or the path of its ``.npz``
        file. Its keys must be ``ctrl``'s network names and ``'psi'``, each
        of the right shape, finite (psi >= 0).
    name : str, optional
        The new controller's name (default: ``ctrl``'s).

    Returns
    -------
    NeuralSMCController
    """
    _check_ctrl(ctrl)
    theta, psi = _checked(ctrl, _load(weights))
    f_nets, G_nets = ctrl.networks_with_weights(theta)
    tunables = {key: ctrl.params[ctrl.param(key)]
                for key in _TUNABLES + (("Lambda",) if ctrl.order == 2 else ())}
    new = type(ctrl)(ctrl.plant, f_nets, G_nets, **ctrl._construction, **tunables,
                     psi0=psi, name=ctrl.name if name is None else name)
    # the rates and leakages too, as they are now in ctrl's params (the networks carry
    # the defaults)
    old, pre = ctrl.law.prefix, new.law.prefix
    for key, value in ctrl.params.items():
        if key.startswith((old + "rate_", old + "sigma_")):
            new.params[pre + key[len(old):]] = value
    return new
