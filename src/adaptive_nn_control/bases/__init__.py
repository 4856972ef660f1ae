"""Pluggable bases for linear-in-the-parameters networks.

Every basis derives from :class:`Basis`; its module docstring lists the
methods a new basis must provide.
"""

from .base import Basis
from .custom import FunctionBasis
from .gaussian import GaussianRBF, NormalizedGaussianRBF
from .hat import HatBasis
from .mra import MultiResolutionRBF
from .product import TensorProductBasis

__all__ = [
    "Basis",
    "FunctionBasis",
    "GaussianRBF",
    "HatBasis",
    "MultiResolutionRBF",
    "NormalizedGaussianRBF",
    "TensorProductBasis",
]
