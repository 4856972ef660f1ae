"""Pareto fronts of tracking error against control effort, and comparisons at equal effort.

A higher-gain controller tracks better and spends more; a ranking at one
tuning per controller says more about the tunings than about the methods.
So each controller is run over a range of its aggressiveness, and each run
is a point (effort, error). A point *dominates* another if it is no worse in
both and better in one; a controller's **front** is its set of points that
no other point of its own dominates, sorted by effort (error then falls as
effort grows).

Two fronts are compared at **equal effort** over the range of effort both
cover: the error of each front at an effort between two of its points is
interpolated linearly in log(effort) and log(error) (the fronts are close to
straight lines there; outside a front's range nothing is assumed). The ratio
of the two errors along that range says which tracks better at equal effort,
by how much, and where the fronts cross. Where the ranges do not overlap,
only dominance between the points themselves is claimed.

>>> a = Front("a", effort=[1.0, 10.0], error=[1.0, 0.1])
>>> b = Front("b", effort=[1.0, 10.0], error=[2.0, 0.2])
>>> compare_fronts(a, b).outcome
'a better'
"""

from dataclasses import dataclass, field

import numpy as np

from .._checks import integer, name_string, real_array, real_scalar

__all__ = ["pareto_front", "Front", "FrontComparison", "compare_fronts", "TIE"]

#: Error ratios within this factor of 1 are called a tie (a 5% difference in
#: error is within what a change of solver tolerance or of seed moves).
TIE = 1.05


def _points(effort, error, argname="effort, error"):
    effort = real_array(effort, "effort", "a 1-D array of efforts (numbers)", finite=False)
    error = real_array(error, "error", "a 1-D array of errors (numbers)", finite=False)
    if effort.ndim != 1 or effort.shape != error.shape:
        raise ValueError(f"{argname}: expected two 1-D arrays of the same length; received "
                         f"shapes {effort.shape} and {error.shape}")
    return effort, error


def pareto_front(effort, error):
    """Indices of the points no other point dominates, sorted by effort.

    Point i dominates point j if ``effort[i] <= effort[j]`` and ``error[i] <=
    error[j]`` with one of them strict. Points with a non-finite or negative
    coordinate (a failed or meaningless run) are left out. Of identical
    points the first is kept.

    Parameters
    ----------
    effort, error : array_like, shape (N,)

    Returns
    -------
    ndarray of int
        Indices into the inputs; along them effort increases strictly and
        error decreases strictly.

    Examples
    --------
    >>> pareto_front([1.0, 2.0, 3.0, 2.5], [3.0, 1.0, 0.5, 2.0]).tolist()
    [0, 1, 2]
    """
    effort, error = _points(effort, error)
    ok = np.flatnonzero(np.isfinite(effort) & np.isfinite(error) & (effort >= 0) & (error >= 0))
    order = ok[np.lexsort((ok, error[ok], effort[ok]))]   # by effort, then error, then index
    keep, best = [], np.inf
    for i in order:
        if error[i] < best:
            keep.append(i)
            best = error[i]
    return np.array(keep, dtype=int)


@dataclass(frozen=True, eq=False)
class Front:
    """One controller's front: efforts increasing, errors decreasing.

    ``Front(label, effort, error)`` keeps the non-dominated points of the
    given ones (:func:`pareto_front`); ``levels`` (optional, same length as
    the given points) are the tunings behind them and are filtered alike.
    Fronts compare by identity (``==`` of arrays has no single truth value).
    """

    label: str
    effort: np.ndarray
    error: np.ndarray
    levels: np.ndarray = field(default=None)

    def __post_init__(self):
        name_string(self.label, "label")
        effort, error = _points(self.effort, self.error)
        keep = pareto_front(effort, error)
        if self.levels is not None:
            levels = real_array(self.levels, "levels", "the tuning level of each point",
                                finite=False)
            if levels.shape != effort.shape:
                raise ValueError(f"levels: expected one level per point ({effort.size}); "
                                 f"received shape {levels.shape}")
            object.__setattr__(self, "levels", levels[keep])
        object.__setattr__(self, "effort", effort[keep])
        object.__setattr__(self, "error", error[keep])

    def __len__(self):
        return int(self.effort.size)

    @property
    def span(self):
        """``(lowest effort, highest effort)`` of the front; None if it is empty."""
        return (float(self.effort[0]), float(self.effort[-1])) if len(self) else None

    def error_at(self, effort):
        """Error of the front at efforts inside its span (log-log interpolation).

        A segment that starts at zero effort or ends at zero error has no
        log-log line: it is interpolated linearly. Raises ValueError for an effort outside the span: a front says
        nothing beyond its own points.
        """
        E = real_array(effort, "effort", "an effort or an array of efforts (numbers)")
        lo, hi = self.span if len(self) else (np.nan, np.nan)
        if not len(self) or np.any(~(E >= lo * (1 - 1e-12)) | ~(E <= hi * (1 + 1e-12))):
            raise ValueError(f"effort: expected values inside the front's span {self.span} "
                             f"of {self.label!r}; received {E.tolist()}")
        if len(self) == 1:
            return np.full(E.shape, float(self.error[0]))
        E = np.clip(E, lo, hi)
        k = np.clip(np.searchsorted(self.effort, E, side="right") - 1, 0, len(self) - 2)
        x0, x1, y0, y1 = self.effort[k], self.effort[k + 1], self.error[k], self.error[k + 1]
        linear = y0 + (E - x0) / (x1 - x0) * (y1 - y0)
        with np.errstate(divide="ignore", invalid="ignore"):
            w = np.log(E / x0) / np.log(x1 / x0)
            loglog = y0 * (y1 / y0) ** w
        return np.where((x0 > 0) & (y1 > 0), loglog, linear)

    def dominates(self, other):
        """True if every point of ``other`` is dominated by a point of this front."""
        if not len(self) or not len(other):
            return False
        for e, r in zip(other.effort, other.error):
            better_or_equal = (self.effort <= e) & (self.error <= r)
            strictly = better_or_equal & ((self.effort < e) | (self.error < r))
            if not strictly.any():
                return False
        return True


@dataclass(frozen=True, eq=False)
class FrontComparison:
    """Two fronts side by side (made by :func:`compare_fronts`).

    Attributes
    ----------
    a, b : Front
    overlap : (float, float) or None
        The range of effort both fronts cover.
    efforts, ratio : ndarray
        A geometric grid over ``overlap``, with both fronts' points inside it,
        and ``error_a / error_b`` on it (empty without overlap).
    crossings : list of float
        Efforts where the ratio passes through 1 (log-interpolated).
    outcome : str
        ``"a better"`` / ``"b better"`` (ratio below / above 1 everywhere on
        the overlap, beyond a tie), ``"tie"`` (within :data:`TIE` everywhere),
        ``"cross"`` (each better somewhere), or, without overlap,
        ``"a dominates"`` / ``"b dominates"`` / ``"disjoint"``.
    a_dominates, b_dominates : bool
        Dominance of the points (:meth:`Front.dominates`), whatever the overlap.
    """

    a: Front
    b: Front
    overlap: tuple
    efforts: np.ndarray
    ratio: np.ndarray
    crossings: list
    outcome: str
    a_dominates: bool
    b_dominates: bool

    def describe(self, effort_name="effort", error_name="error"):
        """One sentence in plain words, with the figures behind it."""
        a, b = self.a.label, self.b.label
        dom = (f"; {a}'s front dominates {b}'s" if self.a_dominates else
               f"; {b}'s front dominates {a}'s" if self.b_dominates else "")
        if self.overlap is None:
            spans = f"{a} spends {_span(self.a)}, {b} {_span(self.b)}"
            if self.outcome == "disjoint":
                return (f"no common {effort_name} ({spans}) and neither front dominates: no "
                        f"claim at equal {effort_name}")
            winner = a if self.outcome == "a dominates" else b
            return (f"no common {effort_name} ({spans}); {winner}'s points dominate: it tracks "
                    f"better with less {effort_name}")
        olo, ohi = self.overlap
        where = (f"at equal {effort_name} ({_g(olo)} to {_g(ohi)})" if _g(olo) != _g(ohi)
                 else f"where the fronts meet, at {effort_name} {_g(olo)} only")
        lo, hi = np.float64(self.ratio.min()), np.float64(self.ratio.max())
        with np.errstate(divide="ignore"):      # a front at zero error: a ratio 0 or inf
            inv_lo, inv_hi = 1 / lo, 1 / hi
        if self.outcome == "tie":
            return f"{where}, {a} and {b} track alike (error ratio {lo:.2f} to {hi:.2f}){dom}"
        if self.outcome == "a better":
            return (f"{where}, {a} tracks {_range(inv_hi, inv_lo)} better than {b} "
                    f"({error_name}){dom}")
        if self.outcome == "b better":
            return (f"{where}, {b} tracks {_range(lo, hi)} better than {a} "
                    f"({error_name}){dom}")
        cross = ", ".join(_g(c) for c in self.crossings)
        return (f"{where}, the fronts cross at {effort_name} {cross}: {a} is up to "
                f"{_x(inv_lo)} better where it wins, {b} up to {_x(hi)} better where it wins "
                f"({error_name}){dom}")


def _g(v):
    return f"{v:.3g}"


def _x(r):
    return f"{r:.3g}x" if np.isfinite(r) else "infinitely"


def _range(lo, hi):
    """``"1.2x to 3.4x"`` better; ``"as well as to 3.4x"`` when the low end is a tie (< 1)."""
    a, b = _x(lo), _x(hi)
    if a == b:
        return a
    return f"as well as to {b}" if lo < 1 else f"{a} to {b}"


def _span(front):
    lo, hi = front.span
    return _g(lo) if np.isclose(lo, hi) else f"{_g(lo)} to {_g(hi)}"


def _crossing_weight(l0, l1):
    """Where between two log-ratios of opposite sign the line through them is 0 (0 to 1).

    An infinite end (one front at zero error) puts the crossing at the other end.
    """
    if np.isinf(l0) and np.isinf(l1):
        return 0.5
    if np.isinf(l0) or np.isinf(l1):
        return 1.0 if np.isinf(l0) else 0.0
    return l0 / (l0 - l1)


def _ratio(ra, rb):
    """``ra / rb`` elementwise, with 0 / 0 = 1 (both track exactly) and x / 0 = inf."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = ra / rb
    return np.where((ra == 0) & (rb == 0), 1.0, ratio)


def compare_fronts(a, b, num=41, tie=TIE):
    """Compare two fronts at equal effort; see :class:`FrontComparison`.

    Parameters
    ----------
    a, b : Front
    num : int
        Points of the geometric grid over the common effort range.
    tie : float
        Ratios in ``[1 / tie, tie]`` count as equal (>= 1).

    Where both fronts reach zero error the ratio is 1 (equal); where only
    one does, it is 0 or inf (that front is better by any factor).
    """
    num = integer(num, "num", "an integer >= 2 (points of the grid)", low=2)
    tie = real_scalar(tie, "tie", "a finite ratio >= 1", low=1.0)
    for f, nm in ((a, "a"), (b, "b")):
        if not isinstance(f, Front):
            raise TypeError(f"{nm}: expected a Front; received {type(f).__name__}")
        if not len(f):
            raise ValueError(f"{nm}: front {f.label!r} has no points (every run failed?)")
    lo = max(a.span[0], b.span[0])
    hi = min(a.span[1], b.span[1])
    a_dom, b_dom = a.dominates(b), b.dominates(a)
    if not lo <= hi:
        outcome = "a dominates" if a_dom else "b dominates" if b_dom else "disjoint"
        return FrontComparison(a, b, None, np.empty(0), np.empty(0), [], outcome, a_dom, b_dom)
    E = (np.array([lo]) if not hi > lo else np.geomspace(lo, hi, num) if lo > 0
         else np.linspace(lo, hi, num))
    # the fronts' own points inside the overlap: the ratio is piecewise linear in
    # log effort between them, so its extremes are on this grid
    inner = np.concatenate([a.effort, b.effort])
    E = np.unique(np.concatenate([E, inner[(inner >= lo) & (inner <= hi)]]))
    ratio = _ratio(a.error_at(E), b.error_at(E))
    with np.errstate(divide="ignore"):
        lr = np.log(ratio)
    crossings = []
    for i in range(E.size - 1):
        if (lr[i] < 0) != (lr[i + 1] < 0) and lr[i] != lr[i + 1]:
            w = _crossing_weight(lr[i], lr[i + 1])
            crossings.append(float(E[i] ** (1 - w) * E[i + 1] ** w if E[i] > 0
                                   else (1 - w) * E[i] + w * E[i + 1]))
    if np.all(np.abs(lr) <= np.log(tie)):
        outcome = "tie"
    elif np.all(lr <= np.log(tie)):
        outcome = "a better"
    elif np.all(lr >= -np.log(tie)):
        outcome = "b better"
    else:
        outcome = "cross"
    return FrontComparison(a, b, (float(lo), float(hi)), E, ratio, crossings, outcome,
                           a_dom, b_dom)
