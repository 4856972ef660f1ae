"""The numba type of a record's struct, and its Python proxy."""

from numba import types
from numba.experimental import structref

__all__ = ["Record", "RecordStruct", "record_type", "is_record"]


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


def is_record(ty):
    """Whether the numba type ``ty`` is a record's (a NamedTuple's)."""
    return isinstance(ty, types.BaseNamedTuple)


def record_type(rec):
    """The struct type of the NamedTuple type ``rec``: its fields, a record field as a struct."""
    return Record([(name, record_type(ty) if is_record(ty) else ty)
                   for name, ty in zip(rec.fields, rec.types)])
