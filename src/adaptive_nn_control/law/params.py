"""The controller's tunables in ``params``: their names, and their parser.

A controller's tunables live in its python-control ``params`` (each
prefixed, ``nsmc_eps``), so that a run or a sweep can override them.
:func:`parse_params` validates and converts them for the kernel (it is the
method :meth:`NeuralSMCLaw.parse_params
<adaptive_nn_control.law.build.NeuralSMCLaw.parse_params>`).
"""

import numpy as np

from .._checks import real_array, string_keys
from .._numba import as_struct
from . import kernel

__all__ = ["PARAM_NAMES", "parse_params"]


#: Controller tunables held in ``params`` (each prefixed, e.g. ``nsmc_eps``),
#: plus one ``rate_<network>`` and one ``sigma_<network>`` per network (the
#: latter None by default: the network leaks with ``sigma``).
PARAM_NAMES = ("c", "k", "eps", "sigma", "gamma_psi", "psi0", "delta")


def parse_params(law, params):
    """Validate and convert the controller's entries of ``params``.

    Returns a dict of the tunables by name, their per-network ``rates``
    and, under ``"kernel"``, the kernel's
    :class:`~adaptive_nn_control.law.kernel.Tunables`. The result is
    cached per params dict (python-control passes the same dict to every
    call of one simulation), so the hot path pays only an identity check;
    a dict changed in place after it was parsed is therefore not seen
    again (python-control itself runs on a copy of a block's params made
    at the start of each run): pass a new dict, ``{**ctrl.params, ...}``.
    """
    cached = law._cache
    if params is cached[0]:
        return cached[1]
    n, pre = law.n, law.prefix
    string_keys(params)
    unknown = [k for k in params if k.startswith(pre) and k not in law._keys]
    if unknown:
        raise ValueError(
            f"params: unknown controller parameter(s) {sorted(unknown)}; "
            f"known: {sorted(law._keys)}")

    def get(key):
        return params[pre + key] if (pre + key) in params else law.defaults[pre + key]

    def arr(key, shape, lo, strict=False):
        raw = get(key)
        val = real_array(raw, f"params[{pre + key!r}]", "a number or an array of numbers")
        try:
            val = np.broadcast_to(val, shape).copy()
        except ValueError:
            raise ValueError(f"params[{pre + key!r}]: expected a scalar or shape "
                             f"{shape}; received shape {val.shape}") from None
        if not np.all(np.isfinite(val)):
            raise ValueError(f"params[{pre + key!r}]: expected finite values; "
                             f"received {raw!r}")
        if (np.any(val <= lo) if strict else np.any(val < lo)):
            raise ValueError(f"params[{pre + key!r}]: expected values "
                             f"{'>' if strict else '>='} {lo}; received {raw!r}")
        return val

    out = {
        "c": arr("c", (n,), 0.0, strict=True),
        "k": arr("k", (n,), 0.0, strict=True),
        "eps": float(arr("eps", (), 0.0, strict=True)),
        "sigma": float(arr("sigma", (), 0.0)),
        "gamma_psi": arr("gamma_psi", (n, n + 1), 0.0),
        "psi0": arr("psi0", (n, n + 1), 0.0),
        "delta": float(arr("delta", (), 0.0, strict=True)),
    }
    # Lambda of the filtered error (mechanical plants only; unused, 1, otherwise)
    out["Lambda"] = (arr("Lambda", (n,), 0.0, strict=True) if law.order == 2
                     else np.ones(n))
    rates = np.array([float(arr("rate_" + d["name"], (), 0.0)) for d in law.networks])
    out["rates"] = rates
    # each network's leakage: its own sigma_<name>, else sigma
    sigmas = np.array([out["sigma"] if get("sigma_" + d["name"]) is None
                       else float(arr("sigma_" + d["name"], (), 0.0))
                       for d in law.networks])
    out["sigmas"] = sigmas
    # per-weight rates and leakages, laid out like theta
    sizes = [d["theta"].stop - d["theta"].start for d in law.networks]
    out["rate_theta"] = np.repeat(rates, sizes).astype(float)
    out["sigma_theta"] = np.repeat(sigmas, sizes).astype(float)
    out["kernel"] = kernel.Tunables(
        c=out["c"], k=out["k"], eps=out["eps"], sigma=out["sigma"], delta=out["delta"],
        gamma_psi=out["gamma_psi"], psi0=out["psi0"], rate=out["rate_theta"],
        sigma_theta=out["sigma_theta"], lam=out["Lambda"])
    out["struct"] = as_struct(out["kernel"])
    law._cache = (params, out)
    return out
