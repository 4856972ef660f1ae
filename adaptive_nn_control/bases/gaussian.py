"""Gaussian radial basis functions, plain and normalized."""

import numpy as np

from .base import Basis, _positive_real, _real_array

__all__ = ["GaussianRBF", "NormalizedGaussianRBF"]


def _grid_centres(lower, upper, num):
    what = "a number or a 1-D array of numbers (the domain)"
    lower = np.atleast_1d(_real_array(lower, "lower", what))
    upper = np.atleast_1d(_real_array(upper, "upper", what))
    if lower.ndim != 1 or lower.shape != upper.shape or lower.size == 0:
        raise ValueError(
            f"lower, upper: expected numbers or 1-D arrays of one shape; received "
            f"shapes {lower.shape} and {upper.shape}")
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError(f"lower, upper: expected finite domain bounds; received "
                         f"lower={lower.tolist()}, upper={upper.tolist()}")
    if np.any(lower >= upper):
        raise ValueError(f"lower, upper: expected a domain with lower < upper in every "
                         f"input; received lower={lower.tolist()}, upper={upper.tolist()}")
    if isinstance(num, (bool, np.bool_)):
        raise TypeError(f"num: expected an integer >= 2 per input; received {num!r}")
    num_arr = _real_array(num, "num", "an integer >= 2 or one per input")
    if num_arr.ndim > 1 or num_arr.size not in (1, lower.size):
        raise ValueError(f"num: expected an integer or one per input (shape "
                         f"({lower.size},)); received shape {num_arr.shape}")
    num = np.broadcast_to(num_arr.reshape(-1), lower.shape)
    if np.any(num < 2) or not np.all(np.equal(np.mod(num, 1), 0)):
        raise ValueError(
            f"num: expected an integer >= 2 per input; received {num.tolist()}")
    axes = [np.linspace(lo, hi, int(m)) for lo, hi, m in zip(lower, upper, num)]
    spacing = np.array([ax[1] - ax[0] for ax in axes])
    mesh = np.meshgrid(*axes, indexing="ij")
    return lower, upper, np.stack([m.ravel() for m in mesh], axis=1), spacing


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

    def __init__(self, centres, widths, lower=None, upper=None):
        C = _real_array(centres, "centres", "an array of numbers of shape (k, n_inputs)")
        if C.ndim == 1:
            C = C[:, None]
        if C.ndim != 2 or C.shape[0] == 0:
            raise ValueError(
                "centres: expected a non-empty array of shape (k, n_inputs); "
                f"received shape {np.shape(centres)}")
        W = _real_array(widths, "widths", "a number or an array of numbers > 0")
        try:
            W = np.broadcast_to(W if W.ndim != 1 else W[:, None], C.shape).copy()
        except ValueError:
            raise ValueError(
                f"widths: expected a scalar, shape ({C.shape[0]},) or {C.shape}; "
                f"received shape {np.shape(widths)}") from None
        if not np.all(np.isfinite(C)):
            raise ValueError("centres: expected finite values; every centre must be finite")
        if not (np.all(np.isfinite(W)) and np.all(W > 0)):
            raise ValueError(
                f"widths: expected finite values > 0; received min {W.min():g}")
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
        self._inv_w = 1.0 / W
        self.n_features = C.shape[0]

    @classmethod
    def grid(cls, lower, upper, num, width_factor=1.0):
        """Centres on a regular grid, endpoints included.

        Parameters
        ----------
        lower, upper : float or array_like, shape (n_inputs,)
            Domain; the grid spans it.
        num : int or array_like of int
            Centres per input (>= 2). A multi-input grid is the tensor grid.
        width_factor : float
            Width = ``width_factor`` times the grid spacing, per input.
        """
        lower, upper, C, h = _grid_centres(lower, upper, num)
        width_factor = _positive_real(width_factor, "width_factor")
        return cls(C, width_factor * h[None, :] * np.ones_like(C), lower, upper)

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

    def _evaluate(self, Z):
        return self._normalize(self._exponent(Z))

    def _evaluate_point(self, z):
        return self._normalize(self._exponent_point(z))

    def _kernel_factors(self):
        return [dict(kind="normalized_gaussian", centre=self.centres, inv_width=self._inv_w,
                     bias=False, lower=self.lower, upper=self.upper)]
