"""Ready-made comparison studies, one file per plant.

Each module gives ``<plant>_scenarios()``, ``<plant>_controller_specs()`` and
``<plant>_study()`` (a :class:`~adaptive_nn_control.evaluation.effort_matched.Study`):
the truth-known, model-mismatch, effectiveness-loss and wide-range
scenarios, and the neural controller (paper-exact and smooth), its two
ablations, LQR and gain-scheduled LQR, each with the levels of its
aggressiveness knob. :data:`STUDIES` names them for the ``compare`` command.

- :mod:`.paper`: the paper's example (47);
- :mod:`.short_period`: the aircraft short-period plant, with its stall
  break (:func:`~adaptive_nn_control.short_period_plant`);
- :mod:`.rigid_body`: the rigid body's rates, gyroscopic coupling
  (:func:`~adaptive_nn_control.rigid_body_plant`);
- :mod:`.arm`: the two-link arm, a mechanical plant driven through the
  designer's inertia model, against computed torque and LQR (its own
  controllers: no ablations or gain scheduling).
"""

from .arm import arm_controller, two_link_arm_study
from .paper import paper_study
from .rigid_body import rigid_body_controller, rigid_body_study
from .short_period import short_period_controller, short_period_study

__all__ = ["STUDIES", "paper_study", "short_period_study", "rigid_body_study",
           "two_link_arm_study", "short_period_controller", "rigid_body_controller",
           "arm_controller"]

#: The studies of ``python -m adaptive_nn_control compare``, by name.
STUDIES = {"paper": paper_study, "short-period": short_period_study,
           "rigid-body": rigid_body_study, "two-link-arm": two_link_arm_study}
