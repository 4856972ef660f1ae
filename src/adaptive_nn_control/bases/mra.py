"""The paper's multi-resolution RBF structure."""

import numpy as np

from .._checks import flag
from .base import (_check_size, _domain, _integer, _positive_real, _real_array,
                   compiled_in_kernel)
from .gaussian import GaussianRBF, _inverse_widths

__all__ = ["MultiResolutionRBF"]


@compiled_in_kernel
class MultiResolutionRBF(GaussianRBF):
    r"""Dyadic multi-resolution Gaussian RBFs plus a bias: the paper's networks.

    The paper uses "32 RBF basis functions in a Multi-Resolution Analysis
    structure on a domain of [-8, 8]" without giving the construction. This
    class uses the reading that matches the count exactly, a dyadic ladder
    of Gaussian levels as in a wavelet MRA:

    - level ``l = 0 .. levels-1`` splits the domain into ``2**l`` equal
      cells of width ``h_l = (upper - lower) / 2**l`` and puts one Gaussian
      at the midpoint of each cell, ``c = lower + (i + 1/2) h_l``;
    - its width (standard deviation) is ``width_factor * h_l``, so every
      level overlaps its neighbours in the same proportion and the fine
      levels stay local;
    - a constant bias feature (1) comes last.

    With the defaults (``levels=5``, ``bias=True``) that is 1 + 2 + 4 + 8 + 16
    Gaussians plus the bias: 32 functions. On [-8, 8] the level widths are
    8, 4, 2, 1, 0.5 and the finest centres are -7.5, -6.5, ..., 7.5.

    Why this construction: the levels are nested (each cell of level l
    splits into two cells of level l+1), it is symmetric about the centre
    of the domain, coarse levels carry the trend of a function and fine
    levels its local detail, and the total is the paper's 32. Because the
    coarse levels are wide, their weights learn from data anywhere in the
    domain; locality comes from the fine levels. The basis is *not* a
    partition of unity, so the controller clips estimates of G into their
    bounds where it uses them instead of projecting the weights.

    Parameters
    ----------
    lower, upper : float
        Domain (scalar input). Default [-8, 8], the paper's.
    levels : int
        Number of dyadic levels (>= 1). Default 5.
    bias : bool
        Append a constant feature. Default True.
    width_factor : float
        Width of each Gaussian as a fraction of its level's cell. Default 0.5.
    max_features : int, optional
        Refuse more features than this (``2**levels - 1`` Gaussians plus the
        bias, counted before anything is allocated); default
        :data:`~adaptive_nn_control.bases.base.MAX_FEATURES` (100 000), that
        is ``levels <= 16``.

    Raises
    ------
    TypeError
        If ``levels`` is not an integer (a bool, a float, a string).
    ValueError
        If the domain is not finite with lower < upper, ``levels < 1``, the
        features exceed ``max_features``, or the widths are degenerate.

    Examples
    --------
    >>> b = MultiResolutionRBF()
    >>> b.n_features
    32
    >>> b.level_sizes
    [1, 2, 4, 8, 16]
    """

    def __init__(self, lower=-8.0, upper=8.0, levels=5, bias=True, width_factor=0.5, *,
                 max_features=None):
        lo = _real_array(lower, "lower", "a number (the domain's lower end)")
        hi = _real_array(upper, "upper", "a number (the domain's upper end)")
        if lo.ndim != 0 or hi.ndim != 0:
            raise ValueError(
                "MultiResolutionRBF: lower, upper: expected scalars (one input); "
                "use TensorProductBasis for several inputs; received shapes "
                f"{lo.shape} and {hi.shape}")
        levels = _integer(levels, "levels", 1)
        bias = flag(bias, "bias")
        width_factor = _positive_real(width_factor, "width_factor")
        (lo,), (hi,) = _domain(lo, hi, "MultiResolutionRBF: ")
        count = 2 ** levels - 1 + int(bias) if levels <= 1024 else None
        _check_size(count, "levels", f"levels={levels} (2**{levels} - 1 Gaussians"
                    f"{' and a bias' if bias else ''})", max_features)
        cells = [(hi - lo) / 2 ** level for level in range(levels)]
        with np.errstate(over="ignore", under="ignore"):
            _inverse_widths(width_factor * np.array(cells), "width_factor")
        centres = [lo + (np.arange(2 ** level) + 0.5) * h for level, h in enumerate(cells)]
        widths = [np.full(2 ** level, width_factor * h) for level, h in enumerate(cells)]
        super().__init__(np.concatenate(centres), np.concatenate(widths),
                         lower=[lo], upper=[hi], max_features=max_features)
        self.levels = levels
        self.level_sizes = [2 ** level for level in range(self.levels)]
        self.bias = bool(bias)
        self.width_factor = float(width_factor)
        self.n_features = self.centres.shape[0] + int(self.bias)

    def _evaluate(self, Z):
        phi = super()._evaluate(Z)
        if self.bias:
            phi = np.concatenate([phi, np.ones((phi.shape[0], 1))], axis=1)
        return phi

    def _evaluate_point(self, z):
        phi = super()._evaluate_point(z)
        if self.bias:
            phi = np.append(phi, 1.0)
        return phi

    def _kernel_factors(self):
        return [dict(kind="gaussian", centre=self.centres, inv_width=self._inv_w,
                     bias=self.bias, lower=self.lower, upper=self.upper)]
