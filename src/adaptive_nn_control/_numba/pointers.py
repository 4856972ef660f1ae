"""Compiled functions given to compiled code by their address."""

import threading

from numba import typeof, types

__all__ = ["FunctionPointer", "pointer"]

class FunctionPointer(types.WrapperAddressProtocol):
    """A compiled function for one signature, as compiled code receives it: its address.

    Passed as an argument, it types as numba's first-class function type
    of that signature; the callee's code is not linked into the caller's.
    Made by :func:`pointer`; compiled (or loaded from numba's cache) when
    its address is first needed, or by :meth:`compile`; valid in this
    process (and its forks).
    """

    def __init__(self, dispatcher, signature):
        self._dispatcher = dispatcher
        self._signature = signature
        self.name = dispatcher.py_func.__qualname__
        self._address = None
        self._lock = threading.Lock()

    def compile(self):
        """Compile the function (from numba's cache on disk if it is there); its address."""
        with self._lock:
            if self._address is None:
                self._dispatcher.compile(self._signature.args)
                cres = self._dispatcher.overloads[self._signature.args]
                self._address = cres.library.get_pointer_to_function(
                    cres.fndesc.llvm_cfunc_wrapper_name)
        return self._address

    @property
    def compiled(self):
        """Whether the function is compiled (or loaded) in this process already."""
        return self._address is not None

    def __wrapper_address__(self):
        return self.compile()

    def signature(self):
        return self._signature

    def __repr__(self):
        return f"<FunctionPointer {self.name}{self._signature}>"

    def __reduce__(self):
        raise TypeError(f"{self!r} is an address in this process; it does not pickle")


_POINTERS = {}
_POINTERS_LOCK = threading.Lock()


def pointer(dispatcher, *args):
    """The :class:`FunctionPointer` of the :data:`by_pointer` function ``dispatcher`` for
    arguments like ``args`` (values, whose numba types make the signature, or numba types;
    the function returns nothing).

    One per dispatcher and signature; nothing is compiled until its address is needed.
    """
    sig = types.none(*(a if isinstance(a, types.Type) else typeof(a) for a in args))
    key = (dispatcher, sig)
    with _POINTERS_LOCK:
        if key not in _POINTERS:
            _POINTERS[key] = FunctionPointer(dispatcher, sig)
        return _POINTERS[key]
