"""Sliding-mode gains for any n: bounds on G, pairing, and the M-matrix.

The paper solves the gain inequalities (37)-(45) for n = 2 only. The
general form, for any n, is:

- choose a pairing ``p``: row j of the plant is driven primarily by input
  ``p[j]``;
- build the comparison matrix from the known bounds on G,
  ``M_jj = min |g_{j,p(j)}|`` and ``M_jk = -max |g_{j,p(k)}|`` (k != j);
- require M to be a nonsingular M-matrix (the generalized stabilizability
  condition (46)); then every G inside the bounds is nonsingular;
- per channel m (q = (1, u_1, ..., u_n)), ``a_m = M^-1 (psi_m * |t_m|)``
  with ``t_jm = tanh(s_j q_m / eps)``, and
  ``u_s[p(k)] = -sgn(s_k) sgn(g_{k,p(k)}) sum_m a_km |q_m|``.

For n = 2 and the identity pairing this is exactly (44)-(45), with
``K_km = a_km / |t_km|``; it has no division by ``tanh(s/eps)``.

The derivation, with the proof sketch that (23) holds, is on the theory
page of the documentation (``docs/theory.md``, "The sliding term for any n").
"""

import itertools
import math

import numpy as np
from scipy.special import lambertw

from .._checks import integer, real_array, real_scalar

__all__ = [
    "KAPPA",
    "check_bounds",
    "comparison_matrix",
    "m_matrix_margin",
    "find_pairing",
    "sliding_control",
]

#: kappa in (26): ``|eta| - eta tanh(eta/eps) <= kappa eps``; kappa = W(1/e).
KAPPA = float(np.real(lambertw(1.0 / math.e)))

#: Largest n for which ``find_pairing`` searches all n! pairings.
MAX_AUTO_PAIRING_N = 8


def check_bounds(lower, upper, n=None, name="G"):
    """Validate elementwise bounds on G and return them as float arrays.

    Raises
    ------
    ValueError
        On a wrong shape, a non-finite entry, or a lower bound above its
        upper bound (naming the entry).
    """
    L = _real_matrix(lower, f"{name}_lower")
    U = _real_matrix(upper, f"{name}_upper")
    if L.ndim == 0 and U.ndim == 0 and (n in (None, 1)):
        L, U = L.reshape(1, 1), U.reshape(1, 1)
    for arr, which in ((L, "lower"), (U, "upper")):
        if arr.ndim != 2 or arr.shape[0] != arr.shape[1] or (n is not None and arr.shape != (n, n)):
            want = f"({n}, {n})" if n is not None else "(n, n)"
            raise ValueError(
                f"{name}_{which}: expected shape {want}; received {arr.shape}")
        if not np.all(np.isfinite(arr)):
            j, k = np.argwhere(~np.isfinite(arr))[0]
            raise ValueError(
                f"{name}_{which}[{j},{k}]: expected a finite bound; received {arr[j, k]:g}")
    bad = np.argwhere(L > U)
    if bad.size:
        j, k = bad[0]
        raise ValueError(
            f"{name}_lower, {name}_upper: expected lower <= upper in every entry; received "
            f"bounds for {name}[{j},{k}]: lower {L[j, k]:g} > upper {U[j, k]:g}")
    return L, U


def _real_matrix(value, argname):
    """``value`` as a float array (a copy), or TypeError naming ``argname``."""
    return real_array(value, argname, "an (n, n) array of numbers")


def _check_pairing(pairing, n):
    """A permutation of 0..n-1 as a tuple of ints."""
    if isinstance(pairing, str):
        raise ValueError(f"pairing: expected a permutation of 0..{n - 1}; received {pairing!r}")
    try:
        items = list(pairing)
    except TypeError:
        raise TypeError(
            f"pairing: expected 'auto' or a sequence of ints; received {pairing!r}") from None
    p = tuple(integer(i, f"pairing[{k}]", "an input index (an int)") for k, i in enumerate(items))
    if sorted(p) != list(range(n)):
        raise ValueError(
            f"pairing: expected a permutation of 0..{n - 1}; received {list(p)}")
    return p


def comparison_matrix(lower, upper, pairing):
    """The comparison matrix M of the bounds under a pairing.

    Parameters
    ----------
    lower, upper : ndarray, shape (n, n)
        Elementwise bounds on G.
    pairing : sequence of int
        ``pairing[j]`` is the input that drives row j.

    Returns
    -------
    M : ndarray, shape (n, n), or None
        None if some paired (diagonal) interval contains 0, since then no
        sign is known.
    """
    L, U = check_bounds(lower, upper)
    p = _check_pairing(pairing, L.shape[0])
    return _comparison_matrix(L, U, p)


def _comparison_matrix(L, U, pairing):
    """:func:`comparison_matrix` on checked bounds and a checked pairing."""
    p = np.asarray(pairing, dtype=int)
    Lp, Up = L[:, p], U[:, p]                      # column k of Lp is input p(k)
    mag_max = np.maximum(np.abs(Lp), np.abs(Up))
    M = -mag_max
    d = np.diag(Lp) * np.diag(Up)
    if np.any(d <= 0):
        return None
    np.fill_diagonal(M, np.minimum(np.abs(np.diag(Lp)), np.abs(np.diag(Up))))
    return M


def m_matrix_margin(M):
    """Spectral radius of the Jacobi matrix ``D^-1 N`` of ``M = D - N``.

    A Z-matrix with a positive diagonal is a nonsingular M-matrix exactly
    when this is < 1. Smaller is more robust (and gives smaller gains).
    """
    M = _real_matrix(M, "M")
    if M.ndim != 2 or M.shape[0] != M.shape[1] or M.shape[0] == 0:
        raise ValueError(f"M: expected a square (n, n) matrix; received shape {M.shape}")
    if not np.all(np.isfinite(M)):
        raise ValueError("M: expected finite entries")
    if not np.all(np.diag(M) > 0):
        raise ValueError(f"M: expected a positive diagonal (a comparison matrix); received "
                         f"diagonal {np.diag(M).tolist()}")
    return _m_matrix_margin(M)


def _m_matrix_margin(M):
    """:func:`m_matrix_margin` on a checked matrix."""
    D = np.diag(M)
    J = -M / D[:, None]
    np.fill_diagonal(J, 0.0)
    if J.shape[0] == 1:
        return 0.0
    return float(np.max(np.abs(np.linalg.eigvals(J))))


def find_pairing(lower, upper, pairing="auto"):
    """Choose (or check) the input-output pairing and return ``(p, M, rho)``.

    Parameters
    ----------
    lower, upper : ndarray, shape (n, n)
        Elementwise bounds on G.
    pairing : 'auto' or sequence of int
        'auto' tries every permutation (n <= 8) and keeps the one with the
        smallest Jacobi spectral radius ``rho``; a sequence is checked.

    Returns
    -------
    pairing : tuple of int
    M : ndarray, shape (n, n)
    rho : float
        ``m_matrix_margin(M)``, < 1.

    Raises
    ------
    ValueError
        If the given pairing is not a permutation or fails the M-matrix
        condition, or if no pairing passes; the message names the pairing
        that came closest and by how much.

    Examples
    --------
    >>> import numpy as np
    >>> L = np.array([[0.001, 0.02], [0.02, 0.01]])
    >>> U = np.array([[0.003, 0.10], [0.13, 0.03]])
    >>> p, M, rho = find_pairing(L, U)
    >>> p, rho < 1
    ((1, 0), True)
    """
    L, U = check_bounds(lower, upper)
    n = L.shape[0]
    if isinstance(pairing, str):
        if pairing != "auto":
            raise ValueError(f"pairing: expected 'auto' or a permutation; received {pairing!r}")
        if n > MAX_AUTO_PAIRING_N:
            raise ValueError(
                f"pairing: 'auto' searches all n! pairings only for n <= "
                f"{MAX_AUTO_PAIRING_N}; received n = {n}; pass a permutation")
        candidates = itertools.permutations(range(n))
    else:
        candidates = [_check_pairing(pairing, n)]
    best = None          # (rho, p, M) of the best pairing that passes
    closest = None       # (rho, p) of the best pairing overall
    zero_diag = []
    for p in candidates:
        M = _comparison_matrix(L, U, p)
        if M is None:
            zero_diag.append(p)
            continue
        rho = _m_matrix_margin(M)
        if closest is None or rho < closest[0]:
            closest = (rho, p)
        if rho < 1.0 - 1e-12 and (best is None or rho < best[0]):
            best = (rho, p, M)
    if best is not None:
        return best[1], best[2], best[0]
    scope = "for every pairing" if isinstance(pairing, str) else f"for pairing {list(candidates[0])}"

    def zero_entries(p):
        return ", ".join(f"G[{j},{k}] in [{L[j, k]:g}, {U[j, k]:g}]"
                         for j, k in enumerate(p) if L[j, k] * U[j, k] <= 0)

    if closest is None:
        if isinstance(pairing, str):
            detail = ("every pairing has a paired interval that contains 0 (e.g. pairing "
                      f"{list(zero_diag[0])}: {zero_entries(zero_diag[0])})")
        else:
            p0 = zero_diag[0]
            many = sum(L[j, k] * U[j, k] <= 0 for j, k in enumerate(p0)) > 1
            detail = (f"the paired interval{'s' if many else ''} {zero_entries(p0)} "
                      f"contain{'' if many else 's'} 0")
        raise ValueError(
            f"G_lower, G_upper: M-matrix condition fails {scope}: {detail}, so no sign "
            "of the control authority is known; the paired (diagonal) intervals must "
            f"exclude 0 (received lower={L.tolist()}, upper={U.tolist()})")
    rho, p = closest
    extra = ""
    if zero_diag:
        extra = (f"; {len(zero_diag)} other pairing(s) have a paired interval that "
                 "contains 0")
    which = "the closest pairing" if isinstance(pairing, str) else "the pairing"
    raise ValueError(
        f"G_lower, G_upper: M-matrix condition fails {scope}: {which} "
        f"{list(p)} (row j driven by input p[j]) has Jacobi spectral radius {rho:.4g}, "
        f"needs < 1 (too large by {rho - 1:.3g}); the off-diagonal bounds are too "
        f"large for the diagonal lower bounds{extra}")


def sliding_control(s, q, psi, eps, Minv, pairing, diag_sign, delta=None):
    """The sliding-mode term ``u_s`` that satisfies inequality (23).

    Parameters
    ----------
    s : ndarray, shape (n,)
        Sliding variables (15).
    q : ndarray, shape (n+1,)
        Channels ``(1, u_1, ..., u_n)``, u the certainty-equivalent control.
    psi : ndarray, shape (n, n+1)
        Reconstruction-error bounds; ``psi[j, m]`` belongs to the function
        multiplying ``q_m`` in row j.
    eps : float
        Boundary layer of the tanh smoothing.
    Minv : ndarray, shape (n, n)
        Inverse of the comparison matrix (elementwise >= 0).
    pairing : ndarray of int, shape (n,)
    diag_sign : ndarray, shape (n,)
        ``sgn g_{k,p(k)}``, known from the bounds.
    delta : float or None
        None: the paper-exact ``sgn(s_k)``. A number > 0: the smooth variant
        ``tanh(s_k / delta)`` (not in the paper). Inequality (23) then holds
        up to a residual ``kappa * delta * |g_{j,p(j)}| * sum_m a_jm |q_m|`` in
        row j, at most ``kappa * delta * max|g_{j,p(j)}| * sum_m a_jm |q_m|``,
        which widens the ultimate bound.

    Returns
    -------
    u_s : ndarray, shape (n,)
    """
    s, q, psi, eps, Minv, pairing, diag_sign, delta = _check_sliding_args(
        s, q, psi, eps, Minv, pairing, diag_sign, delta)
    t = np.tanh(np.outer(s, q) / eps)              # t_jm = tanh(s_j q_m / eps)
    sw = np.sign(s) if delta is None else np.tanh(s / delta)
    return _sliding(q, t, psi, Minv, pairing, diag_sign, sw)


def _check_sliding_args(s, q, psi, eps, Minv, pairing, diag_sign, delta):
    """Validate the arguments of :func:`sliding_control`."""
    def vec(value, name, shape):
        arr = _real_matrix(value, name)
        if arr.shape != shape:
            raise ValueError(f"{name}: expected shape {shape}; received {arr.shape}")
        if not np.all(np.isfinite(arr)):
            raise ValueError(f"{name}: expected finite values; received {arr.tolist()}")
        return arr

    s = np.atleast_1d(_real_matrix(s, "s"))
    if s.ndim != 1 or s.size == 0:
        raise ValueError(f"s: expected shape (n,); received {s.shape}")
    n = s.size
    s = vec(s, "s", (n,))
    q = vec(q, "q", (n + 1,))
    psi = vec(psi, "psi", (n, n + 1))
    if np.any(psi < 0):
        raise ValueError(f"psi: expected values >= 0; received min {psi.min():g}")
    Minv = vec(Minv, "Minv", (n, n))
    for val, nm in ((eps, "eps"), (delta, "delta")):
        if nm == "delta" and val is None:
            continue
        real_scalar(val, nm, "a finite number > 0", low=0.0, strict=True)
    p = np.asarray(_check_pairing(pairing, n), dtype=int)
    diag_sign = vec(diag_sign, "diag_sign", (n,))
    if not np.all(np.abs(diag_sign) == 1):
        raise ValueError(f"diag_sign: expected entries +1 or -1; received {diag_sign.tolist()}")
    return s, q, psi, float(eps), Minv, p, diag_sign, delta


def _sliding(q, t, psi, Minv, pairing, diag_sign, sw):
    """Core of :func:`sliding_control`, given t = tanh(s q^T / eps) and the switch sw.

    The controller's right-hand side calls this directly (it needs t for the
    psi update anyway), so the property tests of ``sliding_control`` cover it.
    """
    # psi >= 0 in exact arithmetic; guard against solver round-off below 0
    a = Minv @ (np.maximum(psi, 0.0) * np.abs(t))  # a_m = M^-1 (psi_m * |t_m|)
    b = a @ np.abs(q)                              # sum_m a_km |q_m|
    u_s = np.empty_like(b)
    u_s[pairing] = -sw * diag_sign * b             # u_s[p(k)] = -sgn(s_k) ... (33)-(34)
    return u_s
