"""Pareto fronts and comparisons at equal effort: what the definitions guarantee."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from adaptive_nn_control.evaluation.pareto import TIE, Front, compare_fronts, pareto_front

HYP = settings(derandomize=True, max_examples=200, deadline=None)
points = st.lists(st.tuples(st.floats(0.01, 100.0), st.floats(0.001, 10.0)),
                  min_size=1, max_size=12)


def _dominates(p, q):
    return p[0] <= q[0] and p[1] <= q[1] and (p[0] < q[0] or p[1] < q[1])


@HYP
@given(points)
def test_the_front_is_exactly_the_undominated_points(pts):
    E, R = np.array(pts).T
    keep = pareto_front(E, R)
    kept = {tuple(p) for p in np.array(pts)[keep]}
    for i, p in enumerate(pts):
        dominated = any(_dominates(q, p) for q in pts)
        if i in keep:
            assert not dominated
        else:     # dropped: dominated, or a copy of a kept point
            assert dominated or tuple(p) in kept
    assert np.all(np.diff(E[keep]) > 0) and np.all(np.diff(R[keep]) < 0)


def test_failed_runs_are_not_on_the_front():
    assert pareto_front([1.0, np.nan, 2.0, np.inf], [1.0, 0.1, 0.5, 0.01]).tolist() == [0, 2]


@HYP
@given(points, st.floats(0.1, 0.9))
def test_a_front_scaled_down_is_better_by_that_factor(pts, factor):
    E, R = np.array(pts).T
    b = Front("b", E, R)
    a = Front("a", E, factor * R)
    c = compare_fronts(a, b)
    assert np.allclose(c.ratio, factor)
    assert c.outcome == ("tie" if factor >= 1 / TIE else "a better")
    assert compare_fronts(b, a).outcome == ("tie" if factor >= 1 / TIE else "b better")


@HYP
@given(points, points)
def test_the_comparison_is_antisymmetric(p, q):
    a = Front("a", *np.array(p).T)
    b = Front("b", *np.array(q).T)
    ab, ba = compare_fronts(a, b), compare_fronts(b, a)
    assert ab.overlap == ba.overlap
    assert np.allclose(ab.ratio * ba.ratio, 1.0)
    swap = {"a better": "b better", "b better": "a better", "a dominates": "b dominates",
            "b dominates": "a dominates"}
    assert ba.outcome == swap.get(ab.outcome, ab.outcome)
    assert (ab.a_dominates, ab.b_dominates) == (ba.b_dominates, ba.a_dominates)


@HYP
@given(points, points)
def test_an_outcome_never_contradicts_a_point_of_either_front(p, q):
    """'a better': no point of b inside the overlap tracks better than a's front there."""
    a = Front("a", *np.array(p).T)
    b = Front("b", *np.array(q).T)
    c = compare_fronts(a, b)
    if c.overlap is None:
        return
    lo, hi = c.overlap
    for front, other, sign in ((a, b, 1), (b, a, -1)):
        inside = (front.effort >= lo) & (front.effort <= hi)
        for e, r in zip(front.effort[inside], front.error[inside]):
            ratio = (r / other.error_at(e)) ** sign       # error_a / error_b at e
            if c.outcome == "a better":
                assert ratio <= TIE * (1 + 1e-9)
            if c.outcome == "b better":
                assert ratio >= 1 / TIE * (1 - 1e-9)
            if c.outcome == "tie":
                assert 1 / TIE * (1 - 1e-9) <= ratio <= TIE * (1 + 1e-9)


def test_crossing_fronts_cross_where_the_lines_meet():
    # a: error = 1/E, b: error = 0.1 / sqrt(E) ... they meet at E = 100
    E = np.geomspace(1.0, 1e4, 9)
    a = Front("a", E, 1.0 / E)
    b = Front("b", E, 0.1 / np.sqrt(E))
    c = compare_fronts(a, b)
    assert c.outcome == "cross"
    assert len(c.crossings) == 1 and c.crossings[0] == pytest.approx(100.0, rel=1e-9)
    assert "cross" in c.describe()


def test_disjoint_fronts_claim_only_dominance():
    a = Front("a", [1.0, 2.0], [0.5, 0.4])
    b = Front("b", [5.0, 9.0], [0.9, 0.6])
    c = compare_fronts(a, b)
    assert c.overlap is None and c.outcome == "a dominates" and c.a_dominates
    d = compare_fronts(Front("a", [1.0, 2.0], [0.5, 0.4]), Front("b", [5.0, 9.0], [0.3, 0.2]))
    assert d.outcome == "disjoint" and "no claim" in d.describe()


def test_error_at_says_nothing_outside_the_front():
    f = Front("f", [1.0, 10.0], [1.0, 0.1])
    assert f.error_at(np.sqrt(10.0)) == pytest.approx(np.sqrt(0.1))    # log-log midpoint
    with pytest.raises(ValueError, match="span"):
        f.error_at(20.0)


@pytest.mark.parametrize("make, exc, match", [
    (lambda: Front("f", [1.0, 2.0], [1.0]), ValueError, "same length"),
    (lambda: Front("f", ["a"], [1.0]), TypeError, "effort"),
    (lambda: Front("f", [1.0], [1.0], levels=[1.0, 2.0]), ValueError, "levels"),
    (lambda: compare_fronts(Front("a", [1.0], [1.0]), [1.0]), TypeError, "b: expected a Front"),
    (lambda: compare_fronts(Front("a", [np.nan], [1.0]), Front("b", [1.0], [1.0])), ValueError,
     "no points"),
])
def test_bad_input(make, exc, match):
    with pytest.raises(exc, match=match):
        make()
