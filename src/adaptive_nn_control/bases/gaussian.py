"""Gaussian radial basis functions, plain and normalized."""

import math

import numpy as np

from .base import Basis, _check_size, _domain, _positive_real, _real_array, compiled_in_kernel

__all__ = ["GaussianRBF", "NormalizedGaussianRBF"]


def _grid_num(num, n_inputs):
    """Centres per input of a grid: integers >= 2, one or one per input, as a list of ints."""
    try:
        arr = None if isinstance(num, (bool, np.bool_)) else np.asarray(num)
    except ValueError:                  # a ragged sequence
        arr = None
    if arr is None or arr.dtype.kind not in "iu":
        raise TypeError(f"num: expected an integer >= 2 or one per input; received {num!r}")
    if arr.ndim > 1 or arr.size not in (1, n_inputs):
        raise ValueError(f"num: expected an integer or one per input (shape "
                         f"({n_inputs},)); received shape {arr.shape}")
    num = [int(m) for m in np.broadcast_to(arr.reshape(-1), (n_inputs,))]
    if min(num) < 2:
        raise ValueError(f"num: expected an integer >= 2 per input; received {num}")
    return num


def _grid_centres(lower, upper, num, max_features):
    """``(lower, upper, centres, spacing)`` of a tensor grid, its size checked first."""
    lower, upper = _domain(lower, upper)
    num = _grid_num(num, lower.size)
    _check_size(math.prod(num), "num", f"num={num} centres per input", max_features)
    axes = [np.linspace(lo, hi, m) for lo, hi, m in zip(lower, upper, num)]
    spacing = np.array([ax[1] - ax[0] for ax in axes])
    mesh = np.meshgrid(*axes, indexing="ij")
    return lower, upper, np.stack([m.ravel() for m in mesh], axis=1), spacing


def _inverse_widths(W, argname):
    """``1 / W``; ValueError naming ``argname`` unless every width is finite, > 0, invertible."""
    if not (np.all(np.isfinite(W)) and np.all(W > 0)):
        raise ValueError(
            f"{argname}: expected finite values > 0; received min {W.min():g}, max {W.max():g}")
    with np.errstate(divide="ignore", over="ignore"):
        inv = 1.0 / W
    if not np.all(np.isfinite(inv)):
        raise ValueError(f"{argname}: expected widths whose inverse is finite; received min "
                         f"{W.min():g}")
    return inv


@compiled_in_kernel
class GaussianRBF(Basis):
    r"""Gaussian radial basis functions with given centres and widths.

    .. math:: \xi_i(z) = \exp\Big(-\tfrac12 \sum_d \big((z_d - c_{id}) / w_{id}\big)^2\Big)

    Parameters
    ----------
    centres : array_like, shape (k, n_inputs) or (k,)
        Centres c_i. A 1-D array means scalar inputs.
    widths : float or array_like, shape (k,) or (k, n_inputs)
        Standard deviations w_i (> 0), per function or per function and input.
    lower, upper : array_like, shape (n_inputs,)
        The domain. Defaults to the bounding box of the centres.
    max_features : int, optional
        Refuse more centres than this; default
        :data:`~adaptive_nn_control.bases.base.MAX_FEATURES` (100 000).

    Raises
    ------
    ValueError
        Besides wrong shapes and non-finite numbers: widths whose inverse
        overflows, a squared distance ``((z - c) / w)**2`` that overflows on
        the domain (NaN features), or Gaussians that all underflow to 0 at a
        sample point of the domain (more than about 38 widths from every
        centre; see :func:`~adaptive_nn_control.bases.base.check_basis`).

    See Also
    --------
    GaussianRBF.grid : centres on a regular grid.
    NormalizedGaussianRBF : the same functions divided by their sum.

    Examples
    --------
    >>> import numpy as np
    >>> b = GaussianRBF.grid(-1.0, 1.0, 5)
    >>> b.n_features, b.n_inputs
    (5, 1)
    >>> float(b(0.0)[2])
    1.0
    """

    def __init__(self, centres, widths, lower=None, upper=None, *, max_features=None):
        C = _real_array(centres, "centres", "an array of numbers of shape (k, n_inputs)")
        if C.ndim == 1:
            C = C[:, None]
        if C.ndim != 2 or C.shape[0] == 0:
            raise ValueError(
                "centres: expected a non-empty array of shape (k, n_inputs); "
                f"received shape {np.shape(centres)}")
        _check_size(C.shape[0], "centres", f"{C.shape[0]} centres", max_features)
        W = _real_array(widths, "widths", "a number or an array of numbers > 0")
        try:
            W = np.broadcast_to(W if W.ndim != 1 else W[:, None], C.shape).copy()
        except ValueError:
            raise ValueError(
                f"widths: expected a scalar, shape ({C.shape[0]},) or {C.shape}; "
                f"received shape {np.shape(widths)}") from None
        if not np.all(np.isfinite(C)):
            raise ValueError("centres: expected finite values; every centre must be finite")
        inv_w = _inverse_widths(W, "widths")
        if lower is None and upper is None:
            flat = np.flatnonzero(C.min(axis=0) >= C.max(axis=0))
            if flat.size:
                raise ValueError(
                    "lower, upper: the centres span no domain in input(s) "
                    f"{flat.tolist()} (one centre, or equal centres); pass lower and upper")
        super().__init__(C.min(axis=0) if lower is None else lower,
                         C.max(axis=0) if upper is None else upper)
        if self.lower.size != C.shape[1]:
            raise ValueError(
                f"lower/upper: expected {C.shape[1]} inputs to match the centres; "
                f"received {self.lower.size}")
        self.centres = C
        self.widths = W
        self._inv_w = inv_w
        self.n_features = C.shape[0]
        self._check_exponents()

    def _check_exponents(self):
        """ValueError if ``((z - c) / w)**2`` overflows somewhere on the domain (NaN features)."""
        C, lo, hi = self.centres, self.lower, self.upper
        with np.errstate(over="ignore", invalid="ignore"):
            far = np.maximum(np.abs(hi - C), np.abs(lo - C)) * self._inv_w
            q = np.einsum("kd,kd->k", far, far)
        bad = np.flatnonzero(~np.isfinite(q))
        if bad.size:
            i = bad[0]
            raise ValueError(
                f"centres, widths: expected ((z - c) / w)**2 finite for z in the domain; "
                f"received centre {C[i].tolist()} with width {self.widths[i].tolist()} on "
                f"lower={lo.tolist()}, upper={hi.tolist()}")

    def _check_sample(self, Z, Xi):
        """ValueError if every Gaussian underflows to 0 at a sample point."""
        dead = np.flatnonzero(~np.any(Xi != 0.0, axis=1))
        if dead.size:
            raise ValueError(
                f"{type(self).__name__}: widths: expected Gaussians that do not all underflow "
                f"to 0 on the domain; received widths down to {self.widths.min():g}, and "
                f"every feature is 0 at z = {Z[dead[0]].tolist()}")

    @classmethod
    def grid(cls, lower, upper, num, width_factor=1.0, *, max_features=None):
        """Centres on a regular grid, endpoints included.

        Parameters
        ----------
        lower, upper : float or array_like, shape (n_inputs,)
            Domain; the grid spans it.
        num : int or array_like of int
            Centres per input (>= 2). A multi-input grid is the tensor grid.
        width_factor : float
            Width = ``width_factor`` times the grid spacing, per input.
        max_features : int, optional
            Refuse more centres than this (the product of ``num``, checked
            before any allocation); default
            :data:`~adaptive_nn_control.bases.base.MAX_FEATURES`.
        """
        width_factor = _positive_real(width_factor, "width_factor")
        lower, upper, C, h = _grid_centres(lower, upper, num, max_features)
        with np.errstate(over="ignore", under="ignore"):
            w = width_factor * h
        _inverse_widths(w, "width_factor")
        return cls(C, w[None, :] * np.ones_like(C), lower, upper, max_features=max_features)

    def _exponent(self, Z):
        D = (Z[:, None, :] - self.centres[None, :, :]) * self._inv_w[None, :, :]
        return -0.5 * np.einsum("nkd,nkd->nk", D, D)

    def _exponent_point(self, z):
        D = (z - self.centres) * self._inv_w
        return -0.5 * np.einsum("kd,kd->k", D, D)

    def _evaluate(self, Z):
        return np.exp(self._exponent(Z))

    def _evaluate_point(self, z):
        return np.exp(self._exponent_point(z))

    def _kernel_factors(self):
        return [dict(kind="gaussian", centre=self.centres, inv_width=self._inv_w, bias=False,
                     lower=self.lower, upper=self.upper)]


@compiled_in_kernel
class NormalizedGaussianRBF(GaussianRBF):
    r"""Normalized Gaussians: :math:`\xi_i = \phi_i / \sum_l \phi_l`.

    The features are nonnegative and sum to one everywhere (a partition of
    unity), so ``theta^T xi`` is a convex combination of the weights. A box
    projection of theta onto ``[lower, upper]`` therefore keeps the network's
    output inside that interval; the controller uses this to keep each
    estimate of G inside its known bounds.

    The sum is computed relative to the largest Gaussian, so it never
    underflows to zero far from the centres (where the basis tends to the
    nearest function).

    Examples
    --------
    >>> b = NormalizedGaussianRBF.grid(-1.0, 1.0, 5)
    >>> round(float(b([0.3]).sum()), 12)
    1.0
    """

    partition_of_unity = True

    def _normalize(self, q):
        # log-sum-exp style: subtract the max exponent before exponentiating
        q = q - q.max(axis=-1, keepdims=True)
        phi = np.exp(q)
        return phi / phi.sum(axis=-1, keepdims=True)

    def _check_sample(self, Z, Xi):
        """Nothing to check: normalized relative to the largest, the features never all vanish."""

    def _evaluate(self, Z):
        return self._normalize(self._exponent(Z))

    def _evaluate_point(self, z):
        return self._normalize(self._exponent_point(z))

    def _kernel_factors(self):
        return [dict(kind="normalized_gaussian", centre=self.centres, inv_width=self._inv_w,
                     bias=False, lower=self.lower, upper=self.upper)]
