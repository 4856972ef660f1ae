"""The package's plants: ``ControlAffinePlant``, ``MechanicalPlant``, ``input_transform``,
the demo plants and the arm, through their compiled callbacks
(:meth:`~adaptive_nn_control.ControlAffinePlant.compiled`).

A plant's outputs are its states; its callback ``rhs(t, x, u, p, dx)`` is
its state function, with ``p`` its constants (:data:`~.base.PLANT` kind).
"""

from ..sampled_plant import SampledPlant
from .base import PLANT, CompiledBlock, NotCompilable

__all__ = ["plant_block"]


def plant_block(sys, params):
    """The compiled form of a plant of the package, or None for another kind of block."""
    if isinstance(sys, SampledPlant) or not hasattr(sys, "compiled") or \
            not hasattr(sys, "f"):
        return None
    if sys.noutputs != sys.nstates or sys.outfcn is not None:
        raise NotCompilable(f"plant {sys.name!r}: its outputs are not its states")
    cp = sys.compiled()
    p = cp.params.copy()                 # this run's own: a wrong shape is recorded in it

    def fault(c, k, cp=cp, name=sys.name):
        return cp.shape_fault(c, name)
    return CompiledBlock(sys.name, sys.nstates, sys.ninputs, sys.noutputs, feedthrough=False,
                         c=p, kind=PLANT, update=cp.callback.address, keep=(cp,),
                         source=f"plant {cp.source}", fault=fault)
