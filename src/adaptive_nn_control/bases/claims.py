"""What a basis claims, checked at construction on a seeded sample of its domain.

:class:`~adaptive_nn_control.bases.Basis` runs :func:`check_basis` on every
basis as soon as its constructor returns. This module reads a basis only
through its attributes (``lower``, ``upper``, ``n_features``,
``partition_of_unity``, ``_evaluate``, ``_evaluate_point``,
``_check_sample``), so it imports nothing from the basis classes.
"""

import numbers

import numpy as np

from .._checks import flag

__all__ = ["PARTITION_TOL", "SAMPLE_CORNERS", "SAMPLE_RANDOM", "SAMPLE_SEED", "check_basis",
           "checked_features", "sample_points"]

#: The sample of :func:`sample_points`: at most this many corners of the domain ...
SAMPLE_CORNERS = 64
#: ... and this many uniform random points in it (seed :data:`SAMPLE_SEED`).
SAMPLE_RANDOM = 32
SAMPLE_SEED = 0
#: Tolerance of the partition-of-unity check (on each feature's sign and on the sum).
PARTITION_TOL = 1e-9
_CHECK_CHUNK = 2 ** 20          # features evaluated at once by check_basis


def sample_points(lower, upper):
    """The seeded points :func:`check_basis` evaluates a basis at, shape (N, n_inputs).

    The domain's corners (all ``2**n_inputs`` of them up to
    :data:`SAMPLE_CORNERS`, else that many drawn at random), its centre and
    :data:`SAMPLE_RANDOM` uniform random points, from a generator seeded
    with :data:`SAMPLE_SEED`: at most 97 points, the same ones every time.
    """
    rng = np.random.default_rng(SAMPLE_SEED)
    d = lower.size
    if d <= 6:                                    # 2**6 == SAMPLE_CORNERS
        bits = (np.arange(2 ** d)[:, None] >> np.arange(d)[None, :]) & 1
    else:
        bits = rng.integers(0, 2, size=(SAMPLE_CORNERS, d))
    corners = np.where(bits == 1, upper, lower)
    centre = 0.5 * (lower + upper)
    inside = lower + rng.random((SAMPLE_RANDOM, d)) * (upper - lower)
    return np.vstack([corners, centre, inside])


def _array(values, name):
    """``np.asarray(values)``; TypeError naming ``name`` for a ragged sequence."""
    try:
        return np.asarray(values)
    except ValueError:
        raise TypeError(f"{name}: expected an array of shape (N, n_features); received a "
                        f"ragged sequence ({type(values).__name__})") from None


def checked_features(values, Z, n_features, name):
    """``values`` (features at the points ``Z``) as a float array, or a clear error.

    TypeError if they are not real numbers (a complex result is refused, not
    cast); ValueError if the shape is not (N, n_features) or a value is not
    finite, naming ``name`` and the point.
    """
    arr = _array(values, name)
    if arr.dtype.kind not in "biuf":
        at, lost = 0, ""
        if arr.dtype.kind == "c" and arr.ndim == 2 and arr.shape[0] == Z.shape[0]:
            rows = np.flatnonzero(np.any(arr.imag != 0, axis=1))
            at, lost = (rows[0], " (the imaginary part would be lost)") if rows.size else (0, "")
        raise TypeError(f"{name}: expected real features; received dtype {arr.dtype} at "
                        f"z = {Z[at].tolist()}{lost}")
    if arr.shape != (Z.shape[0], n_features):
        raise ValueError(f"{name}: expected features of shape ({Z.shape[0]}, {n_features}) for "
                         f"{Z.shape[0]} points; received shape {arr.shape}")
    arr = arr.astype(float)
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = np.argwhere(bad)[0]
        raise ValueError(f"{name}: expected finite features; feature {j} is {arr[i, j]} at "
                         f"z = {Z[i].tolist()}")
    return arr


def check_basis(basis):
    """Check a basis's contract and claims on :func:`sample_points`; return it.

    Run on every basis when its constructor returns (see the module
    docstring). ValueError (TypeError for a wrong type) naming the claim or
    attribute, the point and the value:

    - ``n_features`` is an integer >= 1, ``partition_of_unity`` a bool;
    - the features from ``_evaluate`` (the batch) and ``_evaluate_point`` (at
      the centre) are real, finite and ``n_features`` long;
    - a declared ``partition_of_unity`` holds: every feature >= 0 and the sum
      1, both to :data:`PARTITION_TOL`;
    - the basis's own ``_check_sample``.
    """
    cls = type(basis).__name__
    k = getattr(basis, "n_features", None)
    if isinstance(k, (bool, np.bool_)) or not isinstance(k, numbers.Integral):
        raise TypeError(f"{cls}: n_features: expected an integer >= 1 set by the constructor; "
                        f"received {k!r}")
    if k < 1:
        raise ValueError(f"{cls}: n_features: expected an integer >= 1; received {k!r}")
    pou = flag(basis.partition_of_unity, f"{cls}: partition_of_unity")
    Z = sample_points(basis.lower, basis.upper)
    rows = max(1, _CHECK_CHUNK // k)              # bounded memory for a large basis
    Xi = np.vstack([checked_features(basis._evaluate(Z[i:i + rows]), Z[i:i + rows], k,
                                     f"{cls}: features") for i in range(0, Z.shape[0], rows)])
    centre = Z[-SAMPLE_RANDOM - 1]
    checked_features(np.reshape(basis._evaluate_point(centre), (1, -1)), centre[None, :], k,
                     f"{cls}: features (one point)")
    if pou:
        i, j = np.unravel_index(np.argmin(Xi), Xi.shape)
        if Xi[i, j] < -PARTITION_TOL:
            raise ValueError(f"{cls}: partition_of_unity: declared, but feature {j} is "
                             f"{Xi[i, j]:.6g} < 0 at z = {Z[i].tolist()}")
        err = np.abs(Xi.sum(axis=1) - 1.0)
        i = int(np.argmax(err))
        if err[i] > PARTITION_TOL:
            raise ValueError(f"{cls}: partition_of_unity: declared, but the features sum to "
                             f"{Xi[i].sum():.6g} at z = {Z[i].tolist()}")
    basis._check_sample(Z, Xi)
    return basis
