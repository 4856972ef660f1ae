"""The errors of a sweep: :class:`SweepError`, and the traceback of a run in another process."""

__all__ = ["SweepError"]


class SweepError(RuntimeError):
    """A run of a sweep failed and ``errors="raise"`` was asked for.

    The original exception is the ``__cause__``. Attributes: ``index`` (of the
    parameter set), ``params``, ``worker_traceback`` (text) and ``table``, a
    :class:`SweepTable` of the runs that had finished, the failed one
    included, in input order (so that no finished result is lost).
    """

    def __init__(self, message, index=None, params=None, worker_traceback="", table=None):
        super().__init__(message)
        self.index = index
        self.params = params
        self.worker_traceback = worker_traceback
        self.table = table

    def __reduce__(self):               # keep the attributes through pickle
        return (type(self), (str(self), self.index, self.params, self.worker_traceback,
                             self.table))


#: Shown, and pickled, under the module users import it from (``anc.sweep``).
SweepError.__module__ = "adaptive_nn_control.sim.sweep"


class _WorkerTraceback(Exception):
    """Carries the text of a traceback from another process (shown as a cause)."""

    def __str__(self):
        return "\n" + self.args[0]
