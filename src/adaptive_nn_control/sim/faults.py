"""Which block failed, where and why: the context of a fault during a run.

A simulation calls every block's update and output functions thousands of
times. When one of them raises, returns the wrong shape or returns NaN,
the bare exception (a ``ZeroDivisionError`` from a plant's ``f``, a NaN
that python-control reports as an "algebraic loop") says nothing of the
time, the block or the signal. :func:`watched_copy` gives a copy of a
system whose blocks report such faults as :class:`BlockFault`, naming the
block and the call; :func:`diagnose` evaluates a loop's blocks one by one
at a given time and state and names the first signal that is not finite.
"""

import copy

import numpy as np

from .._checks import ShapeError

__all__ = ["BlockFault", "tree_copy", "watched_copy", "diagnose"]


class BlockFault(Exception):
    """A block's update or output function failed (raised or returned a wrong shape)."""

    def __init__(self, block, call, t, message):
        super().__init__(message)
        self.block, self.call, self.t = block, call, t

    def __str__(self):
        what = {"update": "update function (the state derivative)",
                "step": "update function (the state at the next sample)",
                "output": "output function", "input": "inputs"}.get(self.call, self.call)
        return f"block {self.block!r}, its {what}, at t = {self.t:.6g} s: {self.args[0]}"


def _why(exc):
    """What a block's exception says: a user function's wrong shape as it is, else raised ..."""
    if isinstance(exc, ShapeError):     # the block and the time are the fault's own
        return exc.detail
    return f"raised {type(exc).__name__}: {exc}"


def _watched(block, call, fn, size):
    def watched(t, x, u):
        try:
            out = fn(t, x, u)
        except BlockFault:
            raise
        except Exception as exc:
            raise BlockFault(block, call, t, _why(exc)) from exc
        if np.shape(out) != (size,):
            raise BlockFault(block, call, t, f"returned shape {np.shape(out)}, expected "
                                             f"({size},)")
        return out
    return watched


def tree_copy(sys, leaf=None):
    """A shallow copy of ``sys`` and of every block inside it (``leaf(copy)`` on each block).

    python-control writes each run's params into every block
    (``_update_params``); on copies, the caller's system keeps its own.
    """
    clone = copy.copy(sys)
    blocks = getattr(sys, "syslist", None)
    if blocks is not None:
        clone.syslist = [tree_copy(b, leaf) for b in blocks]
    elif leaf is not None:
        leaf(clone)
    return clone


def _update_call(block):
    """How a fault of a block's update is named: a derivative, or the next sample's state."""
    return "step" if block.dt else "update"


def _watch(block):
    block._rhs = _watched(block.name, _update_call(block), block._rhs, block.nstates)
    block._out = _watched(block.name, "output", block._out, block.noutputs)


def watched_copy(sys):
    """A :func:`tree_copy` of ``sys`` whose blocks report their faults as :class:`BlockFault`."""
    return tree_copy(sys, _watch)


def _first_bad(values, labels):
    bad = np.flatnonzero(~np.isfinite(np.asarray(values, dtype=float)))
    return None if bad.size == 0 else labels[int(bad[0])]


def _call(block, call, fn, *args):
    try:
        return fn(*args)
    except BlockFault:
        raise
    except Exception as exc:
        raise BlockFault(block, call, args[0], _why(exc)) from exc


def _check(block, what, values, labels, size, t):
    if np.shape(values) != (size,):
        raise BlockFault(block, what, t, f"returned shape {np.shape(values)}, expected ({size},)")
    bad = _first_bad(values, list(labels))
    if bad is not None:
        raise BlockFault(block, what, t, f"{bad!r} is non-finite (NaN or inf): the closed "
                         "loop diverged there, or the block returned it")


def _static_io(sys, t, x, u):
    """``(ulist, ylist)``: the interconnection's signals at ``(t, x, u)``, as python-control
    resolves them (``_compute_static_io``), but with NaN equal to NaN.

    python-control iterates the blocks' outputs until the inputs stop changing; a NaN
    never equals itself, so a loop with a NaN signal never settles and it reports an
    "algebraic loop" instead of the signal. Here the signals settle, and the checks
    that follow name the first non-finite one.
    """
    n_in, n_out = sys.connect_map.shape          # all the blocks' inputs and outputs
    ulist = sys.input_map @ u
    ylist = np.zeros(n_out + n_in)
    for _ in range(len(sys.syslist) + 1):
        for i, block in enumerate(sys.syslist):
            s0, i0, o0 = sys.state_offset[i], sys.input_offset[i], sys.output_offset[i]
            ylist[o0:o0 + block.noutputs] = np.reshape(
                block._out(t, x[s0:s0 + block.nstates], ulist[i0:i0 + block.ninputs]), -1)
        ylist[n_out:] = ulist
        with np.errstate(invalid="ignore", over="ignore"):   # inf * 0 is the NaN sought
            new = sys.connect_map @ ylist[:n_out] + sys.input_map @ u
        if np.array_equal(new, ulist, equal_nan=True):
            break
        ulist = new
    else:
        raise BlockFault(sys.name, "input", t, "the signals do not settle (an algebraic loop)")
    return ulist, ylist


def _fused(sys, t, x, u, params):
    plant, ctrl = sys.plant, sys.ctrl
    n = plant.nstates
    xp, xc = x[:n], x[n:]
    dxc, y = _call(ctrl.name, "update", ctrl.law.step, xc, xp, u, params)
    _check(ctrl.name, "output", y, ctrl.output_labels, ctrl.noutputs, t)
    _check(ctrl.name, "update", dxc, ctrl.state_labels, ctrl.nstates, t)
    dxp = _call(plant.name, "update", plant.updfcn, t, xp, y[:n], params)
    _check(plant.name, "update", dxp, plant.state_labels, n, t)


def diagnose(sys, t, x, u, params=None):
    """Evaluate ``sys``'s blocks at ``(t, x, u)``; the first fault found, in words (or None).

    Every block's outputs, inputs (as python-control resolves them) and
    state derivative are checked in turn: an exception names the block and
    the call that raised it, a non-finite value the block and the signal.
    """
    x = np.asarray(x, dtype=float)
    u = np.asarray(u, dtype=float)
    bad = _first_bad(x, list(sys.state_labels))
    if bad is not None:
        return f"the state {bad!r} is non-finite at t = {t:.6g} s (the closed loop diverged)"
    try:
        if hasattr(sys, "plant") and hasattr(sys, "ctrl") and not hasattr(sys, "syslist"):
            _fused(sys, t, x, u, {**sys.params, **(params or {})})
            return None
        w = watched_copy(sys)
        w._update_params(params or {})
        if not hasattr(w, "syslist"):
            _check(w.name, "output", w._out(t, x, u), w.output_labels, w.noutputs, t)
            _check(w.name, _update_call(w), w._rhs(t, x, u), w.state_labels, w.nstates, t)
            return None
        ulist, ylist = _static_io(w, t, x, u)
        # every block's outputs first: a non-finite input is some block's output, and the
        # block that made it is the one to name
        blocks = [(b, w.state_offset[i], w.input_offset[i], w.output_offset[i])
                  for i, b in enumerate(w.syslist)]
        for block, s0, i0, o0 in blocks:
            _check(block.name, "output", ylist[o0:o0 + block.noutputs], block.output_labels,
                   block.noutputs, t)
        for block, s0, i0, o0 in blocks:
            _check(block.name, "input", ulist[i0:i0 + block.ninputs], block.input_labels,
                   block.ninputs, t)
        for block, s0, i0, o0 in blocks:
            _check(block.name, _update_call(block),
                   block._rhs(t, x[s0:s0 + block.nstates], ulist[i0:i0 + block.ninputs]),
                   block.state_labels, block.nstates, t)
    except BlockFault as exc:
        return str(exc)
    return None
