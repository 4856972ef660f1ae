"""Structs written from Python, byte for byte as numba's data model lays them out."""

import ctypes
import functools
import struct

from numba import typeof, types

from .recordtype import Record, RecordStruct, record_type

__all__ = ["built", "StructAddress"]

# Compiling the constructor of a struct costs 0.2-0.8 s per record type, most of it in
# unboxing the record's arrays; a run has six. The struct is plain memory laid out as
# numba's data model says, so it is written here with the numbers compiled code would
# write: each array's data pointer, sizes and strides (no meminfo: borrowed), each
# number, each nested struct's meminfo. A field of any other kind takes the compiled
# constructor (structs._make_structs). A test holds the two to the same fields.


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


class _Memory:
    """The memory of a struct written from Python, and what the struct holds.

    numba's runtime owns it through a meminfo made by ``meminfo_new`` (see
    :func:`built`): when the struct's last reference goes, in Python or in
    compiled code, the runtime drops this object, which then does what the
    compiled constructor's destructor does: it releases the reference in
    each field that holds one (a nested struct's; an array's, if compiled
    code assigned an owned array to a field, whose borrowed array has none).
    """

    __slots__ = ("buf", "record", "held")

    def __init__(self, size, record, held):
        self.buf = (ctypes.c_char * size)()
        self.record = record            # the borrowed arrays live as long as the struct
        self.held = held                # offsets of the meminfo pointers the struct owns

    def __del__(self):
        try:
            release = _runtime()[2]
        except Exception:               # the interpreter is shutting down: nothing to free
            return
        for at in self.held:
            address = ctypes.c_void_p.from_buffer(self.buf, at).value
            if address:
                release(address)


def built(record):
    """``record``'s struct written from Python (its arrays borrowed), or None (see above)."""
    inst_type = record_type(typeof(record))
    layout = _layout(inst_type)
    if layout is None:
        return None
    size, fields = layout
    inner = {}
    for name, at, kind, detail in fields:
        if kind == "struct":
            inner[name] = built(getattr(record, name))
            if inner[name] is None:
                return None
    held = [at if kind == "struct" else at + detail[0]       # a struct's, an array's meminfo
            for name, at, kind, detail in fields if kind != "scalar"]
    memory = _Memory(max(size, 1), record, held)
    buf = memory.buf
    rtsys, acquire, _ = _runtime()
    for name, at, kind, detail in fields:
        value = getattr(record, name)
        if kind == "scalar":
            struct.pack_into(detail, buf, at, value)
        elif kind == "struct":                   # a reference of its own, released by _Memory
            struct.pack_into("Q", buf, at, acquire(inner[name]._meminfo))
        else:                        # meminfo and parent stay NULL: the array is borrowed
            nitems_at, itemsize_at, data_at, shape_at, strides_at = detail[2:]
            struct.pack_into("q", buf, at + nitems_at, value.size)
            struct.pack_into("q", buf, at + itemsize_at, value.itemsize)
            struct.pack_into("Q", buf, at + data_at, value.ctypes.data)
            struct.pack_into(f"{value.ndim}q", buf, at + shape_at, *value.shape)
            struct.pack_into(f"{value.ndim}q", buf, at + strides_at, *value.strides)
    mi = rtsys.meminfo_new(ctypes.addressof(buf), memory)    # the runtime owns the memory
    st = RecordStruct._numba_box_(inst_type, mi)
    st._record = record
    return st


class StructAddress:
    """The address of a struct's meminfo, with a reference of its own to the struct, released
    when this object goes: compiled code that receives the address (as an int64) rebuilds the
    struct from it (``sim.blocks._call.struct_at``) while this object lives."""

    __slots__ = ("address", "struct")

    def __init__(self, st):
        self.struct = st
        self.address = int(_runtime()[1](st._meminfo))

    def __del__(self):
        try:
            release = _runtime()[2]
        except Exception:               # the interpreter is shutting down: nothing to free
            return
        release(self.address)

    def __reduce__(self):
        raise TypeError("a StructAddress is an address in this process; it does not pickle")
