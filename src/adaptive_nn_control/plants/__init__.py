"""Plant blocks: control-affine plants ``xdot = f(x) + G(x) u`` and what is built on them.

``affine`` (``control_affine_plant``), ``mechanical`` (``qddot = f + G u``),
``transform`` (an input map in front of a plant), ``compiled`` (the plants'
compiled right-hand sides), ``paper`` (the paper's plant), ``demo/`` (the
short-period and rigid-body plants), ``arm`` (the two-link arm),
``margins`` (bounds on G widened by a margin), ``variants`` (a plant with
lost effectiveness, a designer's scaled model).
"""

from .affine import ControlAffinePlant, control_affine_plant
from .demo import (RIGID_BODY_DOMAIN, SHORT_PERIOD_DOMAIN, rigid_body_bounds, rigid_body_plant,
                   short_period_bounds, short_period_plant)
from .paper import PAPER_A, paper_plant

__all__ = ["ControlAffinePlant", "control_affine_plant", "paper_plant", "PAPER_A",
           "RIGID_BODY_DOMAIN", "SHORT_PERIOD_DOMAIN", "rigid_body_bounds", "rigid_body_plant",
           "short_period_bounds", "short_period_plant"]
