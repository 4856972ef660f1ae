"""Ready-made comparison studies, one file per plant.

Each module gives ``<plant>_scenarios()``, ``<plant>_controller_specs()`` and
``<plant>_study()`` (a :class:`~adaptive_nn_control.studies.effort.Study`):
the truth-known, model-mismatch, effectiveness-loss and wide-range
scenarios, and the neural controller (paper-exact and smooth), its two
ablations, LQR and gain-scheduled LQR, each with the levels of its
aggressiveness knob. :data:`STUDIES` names them for the ``compare`` command.
"""

from .paper import paper_study

__all__ = ["STUDIES", "paper_study"]

#: The studies of ``python -m adaptive_nn_control compare``, by name.
STUDIES = {"paper": paper_study}
