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
structs when it starts a run (:func:`as_structs`, all of them in one call);
:func:`struct_from` does the same inside compiled code.

The engine's large compiled functions (the law, the loop's right-hand
side) call each other through *pointers* (:func:`pointer`): a function
that calls another by name links the callee's code into its own, and LLVM
optimizes and generates it again there, so that the law was turned into
machine code three times (in the law, the right-hand side and the
integrator). Called through its address, each is compiled once.
"""

import ctypes
import functools
import struct
import threading

import numpy as np
from numba import njit, typeof, types
from numba.core import cgutils
from numba.experimental import structref
from numba.extending import intrinsic

__all__ = ["Record", "RecordStruct", "as_struct", "as_structs", "struct_from", "internal",
           "by_pointer", "FunctionPointer", "pointer"]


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


def _is_record(ty):
    return isinstance(ty, types.BaseNamedTuple)


def _record_type(rec):
    """The struct type of the NamedTuple type ``rec``: its fields, a record field as a struct."""
    return Record([(name, _record_type(ty) if _is_record(ty) else ty)
                   for name, ty in zip(rec.fields, rec.types)])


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
            if _is_record(ty):                              # a struct of its own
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
    inst_type = _record_type(rec)
    return inst_type(rec), _struct_codegen(rec, inst_type, borrow=False)


@intrinsic
def _borrowing_structs_from(typingctx, recs):
    """A struct of every NamedTuple of the tuple ``recs``, as :func:`struct_from` makes one,
    whose arrays are borrowed: valid while the records live."""
    inst_types = [_record_type(rec) for rec in recs.types]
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
    made = [_built(r) for r in records]
    if any(st is None for st in made):                  # a field of another kind
        made = _make_structs(records)
        for st, record in zip(made, records):
            st._record = record
    return tuple(made)


# -- structs written from Python --------------------------------------------------------
#
# Compiling the constructor of a struct costs 0.2-0.8 s per record type, most of it in
# unboxing the record's arrays; a run has six. The struct is plain memory laid out as
# numba's data model says, so it is written here with the numbers compiled code would
# write: each array's data pointer, sizes and strides (no meminfo: borrowed), each
# number, each nested struct's meminfo. A field of any other kind takes the compiled
# constructor (_make_structs). A test holds the two to the same fields.

def _offsets(llty, td):
    """The byte offset of each element of the LLVM struct type ``llty`` (C layout), or None
    if they do not add up to the size LLVM gives the struct."""
    out, at = [], 0
    for el in llty.elements:
        align = el.get_abi_alignment(td)
        at = (at + align - 1) // align * align
        out.append(at)
        at += el.get_abi_size(td)
    align = llty.get_abi_alignment(td)
    return out if (at + align - 1) // align * align == llty.get_abi_size(td) else None


def _scalar_format(ty):
    """The :mod:`struct` format of a number field, or None."""
    if isinstance(ty, types.Boolean):
        return "?"
    if isinstance(ty, types.Integer) and ty.bitwidth == 64:
        return "q" if ty.signed else "Q"
    if isinstance(ty, types.Float) and ty.bitwidth == 64:
        return "d"
    return None


_LAYOUTS = {}
_ARRAY_FIELDS = ("meminfo", "parent", "nitems", "itemsize", "data", "shape", "strides")


def _layout(inst_type):
    """``(size, [(name, offset, kind, detail)])`` of a struct type, or None if a field is of a
    kind written only by compiled code."""
    if inst_type in _LAYOUTS:
        return _LAYOUTS[inst_type]
    from numba.core.registry import cpu_target
    ctx = cpu_target.target_context
    td = ctx.target_data
    llty = ctx.data_model_manager[inst_type.get_data_type()].get_value_type()
    offsets = _offsets(llty, td)
    fields = [] if offsets is not None else None
    for (name, ty), at in zip(inst_type.field_dict.items(), offsets or ()):
        array = (_offsets(ctx.get_value_type(ty), td) if isinstance(ty, types.Array)
                 and ctx.data_model_manager[ty]._fields == _ARRAY_FIELDS else None)
        if isinstance(ty, Record):
            fields.append((name, at, "struct", None))
        elif array is not None:
            fields.append((name, at, "array", array))
        elif _scalar_format(ty) is not None:
            fields.append((name, at, "scalar", _scalar_format(ty)))
        else:
            fields = None
            break
    _LAYOUTS[inst_type] = out = None if fields is None else (ctx.get_abi_sizeof(llty), fields)
    return out


@functools.cache
def _runtime():
    """numba's runtime, initialized, and its two C calls that give a meminfo's address."""
    from numba.core.registry import cpu_target
    from numba.core.runtime import _nrt_python, rtsys
    rtsys.initialize(cpu_target.target_context)
    helpers = _nrt_python.c_helpers
    acquire = ctypes.CFUNCTYPE(ctypes.c_void_p, ctypes.py_object)(
        helpers["meminfo_from_pyobject"])
    release = ctypes.CFUNCTYPE(None, ctypes.c_void_p)(helpers["MemInfo_release"])
    return rtsys, acquire, release


def _meminfo_address(mi):
    """The address of the NRT meminfo that the Python object ``mi`` wraps (no reference)."""
    _, acquire, release = _runtime()
    address = acquire(mi)
    release(address)
    return address


def _built(record):
    """``record``'s struct written from Python (its arrays borrowed), or None (see above)."""
    inst_type = _record_type(typeof(record))
    layout = _layout(inst_type)
    if layout is None:
        return None
    size, fields = layout
    inner = []
    for name, at, kind, detail in fields:
        if kind == "struct":
            inner.append(_built(getattr(record, name)))
            if inner[-1] is None:
                return None
    mi = _runtime()[0].meminfo_alloc(max(size, 1))
    buf = (ctypes.c_char * max(size, 1)).from_address(mi.data)
    ctypes.memset(buf, 0, len(buf))
    nested = iter(inner)
    for name, at, kind, detail in fields:
        value = getattr(record, name)
        if kind == "scalar":
            struct.pack_into(detail, buf, at, value)
        elif kind == "struct":
            struct.pack_into("Q", buf, at, _meminfo_address(next(nested)._meminfo))
        else:                        # meminfo and parent stay NULL: the array is borrowed
            nitems_at, itemsize_at, data_at, shape_at, strides_at = detail[2:]
            struct.pack_into("q", buf, at + nitems_at, value.size)
            struct.pack_into("q", buf, at + itemsize_at, value.itemsize)
            struct.pack_into("Q", buf, at + data_at, value.ctypes.data)
            struct.pack_into(f"{value.ndim}q", buf, at + shape_at, *value.shape)
            struct.pack_into(f"{value.ndim}q", buf, at + strides_at, *value.strides)
    st = RecordStruct._numba_box_(inst_type, mi)
    st._record = (record, tuple(inner))              # the arrays and the nested structs
    return st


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


# -- compiled functions called through their address ---------------------------------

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
