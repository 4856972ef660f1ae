"""Records as structs passed by reference: made in compiled code, or written from Python."""

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.experimental import structref
from numba.extending import intrinsic

from .recordtype import RecordStruct, is_record, record_type
from .written import built

__all__ = ["as_struct", "as_structs", "struct_from"]


def _struct_codegen(rec, inst_type, borrow):
    """Code that allocates a struct and fills it with the fields of ``rec``.

    A field that is itself a record (a NamedTuple) becomes a struct of its own.
    """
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
            if is_record(ty):                              # a struct of its own
                inner = inst_type.field_dict[name]
                setattr(data, name, _struct_codegen(ty, inner, borrow)(
                    context, builder, None, [field]))
                continue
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
    inst_type = record_type(rec)
    return inst_type(rec), _struct_codegen(rec, inst_type, borrow=False)


@intrinsic
def _borrowing_structs_from(typingctx, recs):
    """A struct of every NamedTuple of the tuple ``recs``, as :func:`struct_from` makes one,
    whose arrays are borrowed: valid while the records live."""
    inst_types = [record_type(rec) for rec in recs.types]
    out_type = types.Tuple(inst_types)

    def codegen(context, builder, signature, args):
        made = [_struct_codegen(rec, inst, borrow=True)(
                    context, builder, None, [builder.extract_value(args[0], i)])
                for i, (rec, inst) in enumerate(zip(recs.types, inst_types))]
        return context.make_tuple(builder, out_type, made)

    return out_type(recs), codegen


# one compile for all the records of a run (one per record type cost ~0.2 s each)
@njit(cache=True, no_cfunc_wrapper=True)
def _make_structs(recs):
    return _borrowing_structs_from(recs)


def _fixed(record):
    """``record`` with its read-only or non-contiguous arrays copied (its records' too)."""
    # one type for every record of a kind: numba types a read-only array (a law's frozen
    # prior, a default parameter) apart from a writable one, and a copied or unpickled
    # record has writable arrays, so such arrays are copied here (compiled code never
    # writes them) instead of compiling the engine a second time
    fixed = {}
    for name, value in zip(record._fields, record):
        if isinstance(value, np.ndarray) and not (value.flags.writeable
                                                  and value.flags.c_contiguous):
            fixed[name] = np.array(value, order="C")
        elif isinstance(value, tuple) and hasattr(value, "_fields"):
            inner = _fixed(value)
            if inner is not value:
                fixed[name] = inner
    return record._replace(**fixed) if fixed else record


def as_structs(*records):
    """:func:`as_struct` of each record: a tuple of structs."""
    records = tuple(_fixed(r) for r in records)
    made = [built(r) for r in records]
    if any(st is None for st in made):                  # a field of another kind
        made = _make_structs(records)
        for st, record in zip(made, records):
            st._record = record
    return tuple(made)


def as_struct(record):
    """``record`` (a NamedTuple of arrays and numbers) as a struct passed by reference.

    Compiled code reads its fields by the same names (``S.net_row``); a
    field that is itself a NamedTuple is a struct too. The struct borrows
    the record's arrays (no reference counts, so reading a field in a loop
    costs no atomic operation) and keeps the record alive for as long as it
    lives itself; a read-only or non-contiguous array is copied first. One
    conversion costs about ten microseconds. An array that a compiled
    function reads from the struct and returns to Python is a view of the
    struct's memory, valid while the struct lives: the package's compiled
    functions return only arrays of their own or their caller's.
    """
    return as_structs(record)[0]
