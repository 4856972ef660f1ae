"""The demo plants: the aircraft short-period plant and the rigid body, with their bounds on G."""

from ._models import *  # noqa: F401,F403  (split below)
