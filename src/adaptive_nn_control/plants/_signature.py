"""How a user's plant function is called, read from its signature: the one rule.

:func:`_call_form` is used by :func:`~.control_affine_plant`,
:func:`~.mechanical_plant` and :func:`~.input_transform` (their docstrings' Notes
state it: :data:`CALL_FORM_RULE`, put there by :func:`states_the_rule`);
:func:`call_text` shows a form in a message.
"""

import functools
import inspect
import textwrap

import numpy as np

__all__ = ["call_text", "CALL_FORM_RULE", "states_the_rule"]

#: The rule of :func:`_call_form`, in words: the Notes of each builder's docstring.
CALL_FORM_RULE = """\
How a function given here is called is read from its signature. Its
positional parameters count, with or without a default: one is called as
``fun(x)``, two as ``fun(x, params)`` (so ``fun(x, p={...})`` receives the
plant's ``params``, not its default), three as ``fun(t, x, params)`` when
the first two have no default. ``*args`` is room for a second:
``fun(*args)``, ``fun(x, *args)`` and a wrapper of ``(*args, **kwargs)``
(one without ``functools.wraps``) are called as ``fun(x, params)``.
Keyword-only parameters and ``**kwargs`` are never filled, nor are those a
``functools.partial`` binds. A function with more positional parameters
than the form it can be read as (``fun(x, k=2.0, opts=None)``: not
``fun(x, params)``, with ``opts`` left over, nor ``fun(t, x, params)``) is
not guessed: it is refused with a TypeError naming the argument; wrap it
(``lambda x, params: fun(x, params)``) or make the extra parameters
keyword-only (after a ``*``). Lambdas, bound methods, callable objects
(their ``__call__``), ``functools.partial`` and numba dispatchers are read
so; a numpy ufunc by its inputs (``np.negative`` is ``fun(x)``), through a
``functools.partial`` too, less the inputs it binds
(``functools.partial(np.multiply, -1.0)`` is ``fun(x)``), an
``np.vectorize`` by its Python function. A callable whose signature cannot
be read (``operator.itemgetter(0)``) is called as ``fun(x)``. One with no
positional parameter, or more than three required, is refused with a
TypeError naming the argument too. When the check at construction fails,
the message says the form the function was called as (``f: failed when
called as f(x, params) at x = ...``)."""


def states_the_rule(fun):
    """``fun`` with :data:`CALL_FORM_RULE` in its docstring, where it says ``{call_form_rule}``."""
    if fun.__doc__:                                 # (none under python -OO)
        fun.__doc__ = fun.__doc__.replace(
            "{call_form_rule}", textwrap.indent(CALL_FORM_RULE, "    ").strip())
    return fun


def _call_form(fun, name):
    """How the user's function ``fun`` (the argument ``name``) is called: 1, 2 or 3 arguments.

    The one rule for reading a user function's signature, as the docstrings of
    :func:`~.control_affine_plant`, :func:`~.mechanical_plant` and
    :func:`~.input_transform` state it: its positional parameters count, with
    or without a default (1: ``fun(x)``, 2: ``fun(x, params)``); three are
    ``fun(t, x, params)`` when the first two have no default; ``*args`` is room
    for a second; keyword-only parameters and ``**kwargs`` are never filled. A
    function with more positional parameters than the form it can be read as
    (``fun(x, k=2.0, opts=None)``: ``fun(x, params)`` with ``opts`` left over,
    nor ``fun(t, x, params)``, t in x's place) is a TypeError naming ``name``,
    and so is one with no positional parameter or more than three required. A
    numpy ufunc is read by its inputs (``nin``), through a ``functools.partial``
    too (minus the arguments it binds), an ``np.vectorize`` by its Python
    function; a signature that cannot be read gives 1.
    """
    bound, inner = 0, fun
    while isinstance(inner, functools.partial):   # reach through to a ufunc or a vectorize
        bound += len(inner.args)
        inner = inner.func
    if isinstance(inner, np.ufunc):           # (x, /, out=None, ...): out is not an input
        nin = inner.nin - bound
        if nin < 1:
            _refused(name, "one that takes no positional argument")
        if nin > 3:
            _refused(name, f"a numpy function of {nin} inputs (nin)")
        return nin
    if isinstance(inner, np.vectorize):       # (*args, **kwargs): read its Python function
        if inner is fun:
            return _call_form(fun.pyfunc, name)
        return _call_form(functools.partial(inner.pyfunc, *_partial_args(fun)), name)
    try:
        params = inspect.signature(fun).parameters.values()
    except (TypeError, ValueError):           # operator.itemgetter(0), some builtins
        return 1
    positional = [p for p in params if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD)]
    required = sum(1 for p in positional if p.default is p.empty)
    star = any(p.kind == p.VAR_POSITIONAL for p in params)
    if required > 3:
        _refused(name, f"one with {required} required arguments")
    if not positional and not star:
        _refused(name, "one that takes no positional argument")
    # f(t, x, params) needs its first two without a default; else it is read as f(x, params)
    form = 3 if len(positional) >= 3 and required >= 2 else min(max(len(positional), 1), 2)
    if star:
        form = max(form, 2)
    if len(positional) > form:
        names = ", ".join(p.name for p in positional)
        extra = ", ".join(p.name for p in positional[form:])
        shown = {2: f"{name}(x, params)", 3: f"{name}(t, x, params)"}[form]
        _refused(name, f"one with {len(positional)} positional parameters ({names}), "
                       f"{required} of them required; wrap it, e.g. lambda x, params: "
                       f"fun(x, params), or make the extra parameters keyword-only (after "
                       f"a *): it is not guessed, it would be {shown} with {extra} left "
                       f"over ({name}(t, x, params) needs its first two without a default)")
    return form


def _partial_args(fun):
    """The positional arguments a chain of ``functools.partial`` binds, outermost last."""
    args = ()
    while isinstance(fun, functools.partial):
        args = tuple(fun.args) + args
        fun = fun.func
    return args


def call_text(name, form):
    """The call form ``form`` (1, 2, 3) of the function ``name`` as a message shows it."""
    return {1: f"{name}(x)", 2: f"{name}(x, params)", 3: f"{name}(t, x, params)"}[form]


def _refused(name, received):
    raise TypeError(f"{name}: expected a callable of (x), (x, params) or (t, x, params); "
                    f"received {received}")
