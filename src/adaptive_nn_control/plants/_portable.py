"""Blocks that pickle: the user's functions by reference, or by value with cloudpickle.

Blocks travel to process pools and Dask workers by pickle. The package's
own callables are module-level functions or small classes holding their
data, so they pickle by reference. A user's lambda, or a function defined
inside another function, is another matter: the standard pickle cannot
find it by name. When a :class:`Portable` object is pickled, every such
function in its state is sent by value with cloudpickle if cloudpickle is
installed; otherwise pickling raises a :class:`PicklingError` (a
:class:`pickle.PicklingError` and a :class:`TypeError`) that names the
object and the attribute, instead of pickle's own message about
``<lambda>``.

Copies (:func:`copy.copy`, :func:`copy.deepcopy`, python-control's
``sys.copy()``) do not go through pickling, so they work with any
function: they share it, as :mod:`copy` does for functions.

Attributes listed in ``_transient`` (caches, compiled code) are reset in
pickles and deep copies and made again on first use.

python-control 0.10.2's interconnections, state-space and static blocks
hold closures of their own; importing this module registers a reducer with
:mod:`copyreg` that pickles them as objects making the same calls, so
closed loops (and the baselines' python-control blocks) pickle too.
"""

import copy
import copyreg
import pickle
import sys
import types

import control as ct
import numpy as np

__all__ = ["Portable", "PicklingError", "portable", "by_reference"]


class PicklingError(pickle.PicklingError, TypeError):
    """A block holds a function the standard pickle cannot send (and cloudpickle is absent).

    Also a :class:`TypeError`, as the package's other errors about an
    argument of the wrong kind.
    """


def by_reference(fun):
    """Whether the standard pickle can find the function ``fun`` by module and name."""
    if not isinstance(fun, types.FunctionType):
        return True                       # classes, builtins, methods, ufuncs: pickle's rules
    obj = sys.modules.get(getattr(fun, "__module__", None) or "")
    for part in fun.__qualname__.split("."):
        obj = getattr(obj, part, None)
    return obj is fun


class _ByValue:
    """A function pickle cannot find by name, where it sits in a pickled object's state."""

    def __init__(self, fun, where):
        self.fun, self.where = fun, where

    def __reduce__(self):
        try:
            import cloudpickle
        except ImportError:
            raise PicklingError(
                f"{self.where}: expected a function pickle can import by name (defined "
                f"with def at the top level of a module); received {self.fun.__qualname__!r}"
                f" of module {self.fun.__module__!r}, a lambda or a function defined inside "
                "another function. Define it at module level, or install cloudpickle to "
                "send it by value") from None
        return pickle.loads, (cloudpickle.dumps(self.fun),)


def portable(obj, where, _active=None):
    """``obj`` with every function pickle cannot find by name marked to travel by value.

    Looks into dicts, plain lists and tuples, :class:`Portable` objects and
    the package's other plain objects (a
    :class:`~adaptive_nn_control.bases.FunctionBasis` holds a user's
    function too), but not into blocks: a block pickles by its own rules and
    names itself. An object with nothing to mark comes back as it is (the
    same object, so shared references stay shared). ``where`` names ``obj``
    in error messages.
    """
    if isinstance(obj, types.FunctionType):
        return obj if by_reference(obj) else _ByValue(obj, where)
    if isinstance(obj, ct.InputOutputSystem):
        return obj
    active = set() if _active is None else _active
    if id(obj) in active:                       # a cycle: pickle's memo handles it
        return obj
    active.add(id(obj))
    try:
        return _portable_inside(obj, where, active)
    finally:
        active.discard(id(obj))


def _portable_inside(obj, where, active):
    if type(obj) is dict:
        new = {k: portable(v, f"{where}[{k!r}]", active) for k, v in obj.items()}
        return obj if all(new[k] is v for k, v in obj.items()) else new
    if type(obj) in (list, tuple):
        new = [portable(v, f"{where}[{i}]", active) for i, v in enumerate(obj)]
        return obj if all(a is b for a, b in zip(new, obj)) else type(obj)(new)
    if isinstance(obj, Portable):
        state = obj._portable_state(where, active)
    elif _plain_package_object(obj):
        state = {k: portable(v, f"{where}.{k}", active) for k, v in obj.__dict__.items()}
        if all(state[k] is v for k, v in obj.__dict__.items()):
            state = obj.__dict__
    else:
        return obj
    if state is obj.__dict__:
        return obj
    clone = object.__new__(type(obj))
    clone.__dict__.update(state)
    return clone


def _plain_package_object(obj):
    """An object of this package that pickles as its ``__dict__`` (a basis, a network, ...)."""
    cls = type(obj)
    return (cls.__module__.startswith("adaptive_nn_control.") and hasattr(obj, "__dict__")
            and cls.__reduce_ex__ is object.__reduce_ex__ and cls.__reduce__ is object.__reduce__
            and getattr(cls, "__getstate__", object.__getstate__) is object.__getstate__)


class Portable:
    """Mixin for objects that hold the user's functions and may be pickled.

    ``_transient`` maps attributes to the value they take in a pickle or a
    deep copy; :meth:`_pickle_name` names the object in error messages.
    """

    _transient = {}

    def _pickle_name(self):
        return type(self).__name__

    def _portable_state(self, where=None, active=None):
        """The state to pickle: transients reset, functions marked (or ``__dict__`` itself).

        ``where``: how an enclosing object names this one in messages; by
        default this object's name and the attribute.
        """
        state = self.__dict__
        if any(k in state for k in self._transient):
            state = {**state, **{k: v for k, v in self._transient.items() if k in state}}
        name = self._pickle_name()
        new = {k: portable(v, f"{name}: {k}" if where is None else where, active)
               for k, v in state.items()}
        return state if all(new[k] is v for k, v in state.items()) else new

    def __getstate__(self):
        # public attributes first: pickle then reports a function that cannot travel
        # under the name the user gave it (f, G, truth, ...), not an internal one
        state = self._portable_state()
        return {k: state[k] for k in sorted(state, key=lambda k: k.startswith("_"))}

    def __copy__(self):
        clone = object.__new__(type(self))
        clone.__dict__.update(self.__dict__)
        return clone

    def __deepcopy__(self, memo):
        clone = object.__new__(type(self))
        memo[id(self)] = clone
        state = {**self.__dict__, **{k: v for k, v in self._transient.items()
                                    if k in self.__dict__}}
        clone.__dict__.update(copy.deepcopy(state, memo))
        return clone


# -- python-control's own closures ---------------------------------------------------------

class _PythonControlCall:
    """A python-control system's update or output function, as an object that pickles.

    python-control 0.10.2 makes them closures inside ``__init__``: an
    interconnection's (over the system), a state-space system's (``A x + B
    u``, ``C x + D u``) and a static block's (no states: an empty vector).
    This object makes the same call.
    """

    def __init__(self, sys, kind):
        self.sys, self.kind = sys, kind

    def __call__(self, t, x, u, params):
        sys, kind = self.sys, self.kind
        if kind == "interconnected_update":
            sys._update_params(params)
            return sys._rhs(t, x, u)
        if kind == "interconnected_output":
            sys._update_params(params)
            return sys._out(t, x, u)
        if kind == "statespace_update":
            return sys.A @ np.atleast_1d(x) + sys.B @ np.atleast_1d(u)
        if kind == "statespace_output":
            return sys.C @ np.atleast_1d(x) + sys.D @ np.atleast_1d(u)
        return np.zeros(0)                              # "empty": no states or no outputs


#: python-control's closures, by the qualified name of the function that makes them.
_CLOSURES = {"InterconnectedSystem.__init__": "interconnected",
             "StateSpace.__init__": "statespace", "NonlinearIOSystem.__init__": "empty"}


def _reduce_python_control(sys):
    """A python-control system's reduction, its own closures as :class:`_PythonControlCall`."""
    state = sys.__dict__.copy()
    for key, which in (("updfcn", "update"), ("outfcn", "output")):
        maker = getattr(state.get(key), "__qualname__", "").partition(".<locals>")[0]
        if maker in _CLOSURES:
            kind = _CLOSURES[maker]
            state[key] = _PythonControlCall(sys, kind if kind == "empty" else f"{kind}_{which}")
    return copyreg.__newobj__, (type(sys),), state


# pickle and copy consult copyreg for these exact types: every closed loop made with
# ct.interconnect, closed_loop or create_neural_smc_iosystem, and python-control's own
# blocks inside the baselines, pickle
for _cls in (ct.NonlinearIOSystem, ct.InterconnectedSystem, ct.StateSpace, ct.LinearICSystem):
    copyreg.pickle(_cls, _reduce_python_control)
