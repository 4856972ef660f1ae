"""The package's public names and its layers.

The folders say what is the method and what is built around it:
``bases`` and ``plants`` (the inputs of the method), ``law`` (the method),
``sim`` (running it), ``studies`` (what is done with it). Each layer imports
only from the layers below it.
"""

import ast
import pathlib

import adaptive_nn_control as anc

#: Every name of ``__all__`` before the package was split into layers.
NAMES_BEFORE_THE_SPLIT = {
    "ANTI_WINDUP_RULES", "Basis", "ComparisonTable", "ControlAffinePlant", "ControllerSpec",
    "DEFAULT_SOLVER", "DomainWarning", "FunctionBasis", "GaussianRBF", "HatBasis", "KAPPA",
    "MultiResolutionRBF", "Network", "NeuralSMCController", "NormalizedGaussianRBF",
    "PAPER_DEFAULTS", "PaperExample", "RIGID_BODY_DOMAIN", "SHORT_PERIOD_DOMAIN", "Scenario",
    "SimulationError", "SweepError", "SweepTable", "TensorProductBasis", "TrackingMetrics",
    "UUBBound", "best_weights", "chattering_index", "check_domain", "check_in_domain",
    "check_response", "closed_loop", "closed_loop_initial_state", "command_filter",
    "command_filter_initial_state", "comparison_matrix", "control_affine_plant",
    "control_energy", "create_neural_smc_iosystem", "find_pairing", "fit_weights",
    "fixed_smc_baseline", "fused_closed_loop", "gainsched_lqr_baseline", "iae", "ise", "itae",
    "lqr_baseline", "m_matrix_margin", "model_feedforward", "neural_no_sliding_baseline",
    "paper_bounds", "paper_controller", "paper_example", "paper_plant", "paper_reference",
    "peak_error", "plot_approximation", "plot_tracking", "response_metrics", "rigid_body_bounds",
    "rigid_body_plant", "rms_error", "run_comparison", "run_sweep", "save_figure",
    "settling_time", "short_period_bounds", "short_period_plant", "simulate", "sinusoid",
    "sliding_control", "sample_reference", "sweep", "tracking_metrics", "uub_bound",
}

#: Layer of each top-level part of the package (lower imports nothing higher).
LAYERS = {"_checks": 0, "_numba": 0, "bases": 1, "plants": 1, "law": 2, "sim": 3, "studies": 4,
          "cli": 5, "__main__": 5, "__init__": 5}

ROOT = pathlib.Path(anc.__file__).parent


def test_every_name_of_before_still_imports():
    assert NAMES_BEFORE_THE_SPLIT <= set(anc.__all__)
    for name in anc.__all__:
        assert getattr(anc, name) is not None, name


def _part(path):
    rel = path.relative_to(ROOT).parts
    return rel[0][:-3] if len(rel) == 1 else rel[0]


def _imported_parts(path):
    """The top-level parts of the package that ``path`` imports (relative or absolute)."""
    tree = ast.parse(path.read_text())
    pkg = list(path.relative_to(ROOT).parts[:-1])
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[:len(pkg) - node.level + 1] if node.level > 1 else pkg
                mod = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.startswith("adaptive_nn_control"):
                mod = node.module.split(".")[1:]
            else:
                continue
            if mod:
                yield mod[0]
            else:                        # "from . import x" at the top
                yield from (a.name for a in node.names)


def test_no_import_runs_from_a_lower_layer_to_a_higher_one():
    bad = []
    for path in ROOT.rglob("*.py"):
        me = _part(path)
        for other in _imported_parts(path):
            if other in LAYERS and LAYERS[other] > LAYERS[me]:
                bad.append(f"{path.relative_to(ROOT)} imports {other}")
    assert not bad, bad
