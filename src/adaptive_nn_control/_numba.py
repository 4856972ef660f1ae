"""The numba utilities of the compiled code: records passed by reference, one decorator.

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
structs when it starts a run; :func:`struct_from` does the same inside
compiled code.
"""

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.experimental import structref
from numba.extending import intrinsic

__all__ = ["Record", "RecordStruct", "as_struct", "struct_from", "internal"]


#: The decorator of a function of the compiled code that only compiled code
#: calls: cached on disk, numpy's error model (1/0 is inf, as in numpy), and
#: no entry points from Python or C, which numba would otherwise build (and
#: compile) for every function, argument by argument.
internal = njit(cache=True, error_model="numpy", no_cpython_wrapper=True,
                no_cfunc_wrapper=True)


# -- records passed by reference ------------------------------------------------------

@structref.register
class Record(types.StructRef):
    """The numba type of a record's struct: the fields of its NamedTuple, with their types."""

    def preprocess_fields(self, fields):
        return tuple((name, types.unliteral(t)) for name, t in fields)


class RecordStruct(structref.StructRefProxy):
    """A record's struct as Python holds it (made by :func:`as_struct`; read it in compiled code).

    It keeps its record alive: the struct borrows the record's arrays.
    """

    __slots__ = ("_record",)


structref.define_boxing(Record, RecordStruct)


def _struct_codegen(rec, inst_type, borrow):
    """Code that allocates a struct and fills it with the fields of ``rec``."""
    from numba.experimental.jitclass.base import imp_dtor

    def codegen(context, builder, signature, args):
        # allocate and zero the struct, as structref.new does, then fill it field by field
        alloc_type = context.data_model_manager[inst_type.get_data_type()].get_value_type()
        meminfo = context.nrt.meminfo_alloc_dtor(
            builder, context.get_constant(types.uintp, context.get_abi_sizeof(alloc_type)),
            imp_dtor(context, builder.module, inst_type))
        data_ptr = builder.bitcast(context.nrt.meminfo_data(builder, meminfo),
                                   alloc_type.as_pointer())
        builder.store(cgutils.get_null_value(alloc_type), data_ptr)
        inst = context.make_helper(builder, inst_type)
        inst.meminfo = meminfo
        value = inst._getvalue()
        data = structref._Utils(context, builder, inst_type).get_data_struct(value)
        for i, (name, ty) in enumerate(zip(rec.fields, rec.types)):
            field = builder.extract_value(args[0], i)
            if borrow and isinstance(ty, types.Array):
                # no reference count: reading the field in a loop costs no atomic operation
                ary = context.make_array(ty)(context, builder, field)
                ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
                ary.parent = cgutils.get_null_value(ary.parent.type)
                field = ary._getvalue()
            else:
                context.nrt.incref(builder, ty, field)      # the struct holds a reference
            setattr(data, name, field)
        return value

    return codegen


@intrinsic
def struct_from(typingctx, rec):
    """A new struct holding the fields of the NamedTuple ``rec``, by name, and references to
    its arrays (in compiled code; :func:`as_struct` from Python)."""
    inst_type = Record(list(zip(rec.fields, rec.types)))
    return inst_type(rec), _struct_codegen(rec, inst_type, borrow=False)


@intrinsic
def _borrowing_struct_from(typingctx, rec):
    """:func:`struct_from` whose arrays are borrowed: valid while ``rec`` lives."""
    inst_type = Record(list(zip(rec.fields, rec.types)))
    return inst_type(rec), _struct_codegen(rec, inst_type, borrow=True)


@njit(cache=True)
def _make_struct(rec):
    return _borrowing_struct_from(rec)


def as_struct(record):
    """``record`` (a NamedTuple of arrays and numbers) as a struct passed by reference.

    Compiled code reads its fields by the same names (``S.net_row``). The
    struct borrows the record's arrays (no reference counts, so reading a
    field in a loop costs no atomic operation) and keeps the record alive
    for as long as it lives itself; a read-only or non-contiguous array is
    copied first. One conversion costs about ten microseconds. An array that
    a compiled function reads from the struct and returns to Python is a
    view of the struct's memory, valid while the struct lives: the package's
    compiled functions return only arrays of their own or their caller's.
    """
    # one type for every record of a kind: numba types a read-only array (a law's frozen
    # prior, a default parameter) apart from a writable one, and a copied or unpickled
    # record has writable arrays, so such arrays are copied here (compiled code never
    # writes them) instead of compiling the engine a second time
    fixed = {name: np.array(value, order="C") for name, value in zip(record._fields, record)
             if isinstance(value, np.ndarray)
             and not (value.flags.writeable and value.flags.c_contiguous)}
    if fixed:
        record = record._replace(**fixed)
    st = _make_struct(record)
    st._record = record
    return st
