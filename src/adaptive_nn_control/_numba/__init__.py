"""The numba utilities of the compiled code: records passed by reference, function pointers.

The kernel's records (:class:`~adaptive_nn_control.law.kernel.LawSpec`,
:class:`~adaptive_nn_control.law.kernel.FeatureMap`, the loop's
:class:`~adaptive_nn_control.sim.loop.Loop`, ...) are ``NamedTuple``
objects of arrays and numbers: in Python they pickle, compare and print as
data. numba passes a ``NamedTuple`` field by field: one of fifty arrays
arrives as some three hundred and fifty arguments, each typed, unpacked and
reference-counted at every call. That cost most of the engine's compile time
and a share of its run time. :func:`as_struct` gives the same record as a
*struct* passed by reference (numba's ``StructRef``): one pointer per call,
its fields read by the same names (``S.net_row``). The engine makes the
structs when it starts a run (:func:`as_structs`, written from Python: no
constructor to compile); :func:`struct_from` makes one inside compiled code.

The engine's large compiled functions (the law, the loop's right-hand
side) call each other through *pointers* (:func:`pointer`): a function
that calls another by name links the callee's code into its own, and LLVM
optimizes and generates it again there, so that the law was turned into
machine code three times (in the law, the right-hand side and the
integrator). Called through its address, each is compiled once.

The modules: :mod:`.decorators` (how a compiled function is compiled),
:mod:`.recordtype` (a record's struct type), :mod:`.structs` (records as
structs, made in compiled code or from Python), :mod:`.written` (a struct
written from Python as numba lays it out), :mod:`.pointers` (compiled
functions by their address), :mod:`.calls` (a C function, a struct or a buffer by
its address: the graph engine's blocks), :mod:`.search` (a sorted array searched).
"""

from .decorators import by_pointer, internal
from .pointers import FunctionPointer, pointer
from .recordtype import Record, RecordStruct
from .structs import as_struct, as_structs, struct_from
from .written import StructAddress

__all__ = ["Record", "RecordStruct", "StructAddress", "as_struct", "as_structs", "struct_from",
           "internal", "by_pointer", "FunctionPointer", "pointer"]
