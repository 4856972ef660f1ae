"""Metrics of a run, by kind (split next)."""

from .tracking import *  # noqa: F401,F403
from .tracking import __all__  # noqa: F401
