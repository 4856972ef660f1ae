"""One numba utility: records of arrays passed without reference counting.

numba counts references to every array it passes (an atomic increment and
decrement per array, per call). The compiled engine passes records of
dozens of arrays to the law tens of thousands of times per run, and those
counts cost as much as the law's arithmetic. :func:`borrowed` gives the
same record with each array's reference-count handle cleared, so passing
it costs nothing. Its arrays are *borrowed*: they are valid only while the
original record is alive, which the engine guarantees by borrowing only
its own arguments, for the length of the call.
"""

from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

__all__ = ["borrowed"]


def _clear(context, builder, ty, value):
    if isinstance(ty, types.Array):
        ary = context.make_array(ty)(context, builder, value)
        ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
        ary.parent = cgutils.get_null_value(ary.parent.type)
        return ary._getvalue()
    if isinstance(ty, types.BaseTuple):
        out = value
        for i, sub in enumerate(ty):
            out = builder.insert_value(out, _clear(context, builder, sub,
                                                   builder.extract_value(value, i)), i)
        return out
    return value


@intrinsic
def borrowed(typingctx, record):
    """``record`` (an array, or a tuple or NamedTuple of them, nested) without reference counts."""
    sig = record(record)

    def codegen(context, builder, signature, args):
        return _clear(context, builder, signature.args[0], args[0])

    return sig, codegen
