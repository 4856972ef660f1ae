"""The compiled forms of blocks, for the graph engine (:mod:`~adaptive_nn_control.sim.graph`).

:mod:`.base` holds the contract (:class:`~.base.CompiledBlock`), :mod:`.registry`
which form a block gets (:func:`~.registry.compiled_block`); one module per kind:
:mod:`.linear` (``ct.StateSpace``, static gains, summing junctions,
transfer functions in a loop), :mod:`.plant` (the package's plants),
:mod:`.neural` (the neural controller), :mod:`.model_based` (the
baselines on a designer's model: LQR, gain-scheduled LQR, the model
feedforward, computed torque). :mod:`adaptive_nn_control._numba.calls` calls a
block's function, and reads a struct or a buffer, by its address.
"""
