"""The decorators of the compiled code's functions (see the package's docstring)."""

from numba import njit

__all__ = ["internal", "by_pointer"]

#: The decorator of a function of the compiled code that only compiled code
#: calls: cached on disk, numpy's error model (1/0 is inf, as in numpy), and
#: no entry points from Python or C, which numba would otherwise build (and
#: compile) for every function, argument by argument.
internal = njit(cache=True, error_model="numpy", no_cpython_wrapper=True,
                no_cfunc_wrapper=True)

#: The decorator of a compiled function that other compiled code calls through
#: its address (:func:`pointer`): as :data:`internal`, with the C entry point
#: that the address points to.
by_pointer = njit(cache=True, error_model="numpy", no_cpython_wrapper=True)
