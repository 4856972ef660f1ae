"""Gaussian radial basis functions, plain and normalized."""

import numpy as np

from .base import Basis

__all__ = ["GaussianRBF", "NormalizedGaussianRBF"]


def _grid_centres(lower, upper, num):
    lower = np.atleast_1d(np.asarray(lower, dtype=float))
    upper = np.atleast_1d(np.asarray(upper, dtype=float))
    num = np.broadcast_to(np.asarray(num), lower.shape)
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
        C = np.asarray(centres, dtype=float)
        if C.ndim == 1:
            C = C[:, None]
        if C.ndim != 2 or C.shape[0] == 0:
            raise ValueError(
                "centres: expected a non-empty array of shape (k, n_inputs); "
                f"received shape {np.shape(centres)}")
        W = np.asarray(widths, dtype=float)
        try:
            W = np.broadcast_to(W if W.ndim != 1 else W[:, None], C.shape).copy()
        except ValueError:
            raise ValueError(
                f"widths: expected a scalar, shape ({C.shape[0]},) or {C.shape}; "
                f"received shape {np.shape(widths)}") from None
        if not np.all(np.isfinite(C)):
            raise ValueError("centres: every centre must be finite")
        if not (np.all(np.isfinite(W)) and np.all(W > 0)):
            raise ValueError(
                f"widths: expected finite values > 0; received min {W.min():g}")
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
        if not (np.isfinite(width_factor) and width_factor > 0):
            raise ValueError(
                f"width_factor: expected a finite value > 0; received {width_factor!r}")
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
