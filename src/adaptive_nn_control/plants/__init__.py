"""Plant blocks: control-affine plants ``xdot = f(x) + G(x) u``, the paper's and the demo plants."""

from .affine import ControlAffinePlant, control_affine_plant
from .demo import (RIGID_BODY_DOMAIN, SHORT_PERIOD_DOMAIN, rigid_body_bounds, rigid_body_plant,
                   short_period_bounds, short_period_plant)
from .paper import PAPER_A, paper_plant

__all__ = ["ControlAffinePlant", "control_affine_plant", "paper_plant", "PAPER_A",
           "RIGID_BODY_DOMAIN", "SHORT_PERIOD_DOMAIN", "rigid_body_bounds", "rigid_body_plant",
           "short_period_bounds", "short_period_plant"]
