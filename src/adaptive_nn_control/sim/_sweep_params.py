"""The parameter sets of a sweep: the grid of named axes, and the checks of a list of sets."""

import itertools
from collections.abc import Mapping, Sequence

import numpy as np

from .._checks import describe, string_keys

from ._table import _ERROR

__all__ = ["grid"]


def grid(**axes):
    """Every combination of the named axes, as a list of parameter dicts.

    The order is deterministic: the first axis varies slowest, the last
    fastest (as :func:`itertools.product`, axes in the order given).

    Parameters
    ----------
    **axes : sequence
        One keyword per parameter, each a non-empty list, tuple, range or
        1-D array of its values. A single value must be wrapped in a list;
        strings and sets are refused (a string would be swept letter by
        letter, a set has no order).

    Returns
    -------
    list of dict

    Examples
    --------
    >>> grid(nsmc_eps=[0.2, 0.5], seed=range(2))
    [{'nsmc_eps': 0.2, 'seed': 0}, {'nsmc_eps': 0.2, 'seed': 1}, {'nsmc_eps': 0.5, 'seed': 0}, {'nsmc_eps': 0.5, 'seed': 1}]
    """
    if not axes:
        raise ValueError("grid: expected at least one axis, e.g. grid(nsmc_eps=[0.2, 0.5]); "
                         "received none")
    values = []
    for name, axis in axes.items():
        if isinstance(axis, np.ndarray):
            if axis.ndim != 1:
                raise ValueError(f"{name}: expected a 1-D array of values; received an array "
                                 f"of shape {axis.shape} (pass a list of its entries)")
            axis = axis.tolist()
        elif isinstance(axis, (str, bytes)) or not isinstance(axis, Sequence):
            raise TypeError(f"{name}: expected a non-empty sequence of values (list, tuple, "
                            f"range or 1-D array; wrap a single value in a list); received "
                            f"{describe(axis)}")
        if len(axis) == 0:
            raise ValueError(f"{name}: expected a non-empty sequence of values; received an "
                             f"empty {type(axis).__name__}")
        values.append(list(axis))
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*values)]


def _check_param_sets(param_sets):
    if isinstance(param_sets, Mapping):
        raise TypeError("param_sets: expected a sequence of parameter dicts; received a "
                        "single dict (wrap it in a list, or make a grid with grid(**axes))")
    if isinstance(param_sets, (str, bytes)) or not hasattr(param_sets, "__iter__"):
        raise TypeError(f"param_sets: expected a sequence of parameter dicts; received "
                        f"{describe(param_sets)}")
    sets = list(param_sets)
    if not sets:
        raise ValueError("param_sets: expected at least one parameter set; received none")
    for i, p in enumerate(sets):
        if not isinstance(p, Mapping):
            raise TypeError(f"param_sets[{i}]: expected a dict of parameter names to values; "
                            f"received {describe(p)}")
        string_keys(p, f"param_sets[{i}]", "string keys (they become keyword arguments)")
        if _ERROR in p:
            raise ValueError(f"param_sets[{i}]: the name {_ERROR!r} is reserved for the "
                             f"messages of failed runs; rename that parameter")
    return [dict(p) for p in sets]
