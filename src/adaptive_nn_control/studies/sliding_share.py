"""The study of the paper's third claim: when does the sliding mode's share fall?

Section 4 of the paper says that as the networks improve, the sliding mode
takes a smaller share of the control. In the reproduction it grows
(``summary.json`` of ``reproduce``). :func:`run_study` runs the paper's
example under the settings that could change that (the leakage sigma, the
boundary layer eps, faster rates and leakage of psi, psi0 > 0, bounds held
fixed, the smooth variant) and, as controls, with the networks frozen; it
records per window the share and what sets it
(:func:`~adaptive_nn_control.evaluation.share.case_measures`).
:func:`sliding_share_markdown` renders the paragraph of docs/paper_example.md from the
committed result. The command that runs it and writes the result is
:mod:`~adaptive_nn_control.commands.sliding_share`::

    python -m adaptive_nn_control.commands.sliding_share --json docs/results/sliding_share.json

The share and its trend are defined in :mod:`~adaptive_nn_control.evaluation.share`.
"""

from dataclasses import asdict, dataclass

import numpy as np

from .._checks import final_time, flag, real_scalar
from ..law.loops import closed_loop_initial_state
from ..sim.simulate import SimulationError, simulate
from .paper import paper_example
from ..evaluation.share import DEFINITION, FLAT_BAND, PAPER_CLAIM, TREND_VERB, WINDOW, case_measures, trend

__all__ = ["Case", "CASES", "FAST_CASES", "RESULT", "run_study", "sliding_share_markdown"]

#: The committed full run of the study.
RESULT = "docs/results/sliding_share.json"

#: Budget of right-hand-side evaluations per simulated second of each case: the
#: cases that drive psi hard (every channel leaking in 10 s) chatter, and need tens
#: of times the default's evaluations; a run that needs more fails, and says so.
STUDY_EVALUATIONS_PER_SECOND = 200_000


@dataclass(frozen=True)
class Case:
    """One setting of the paper's controller in the study (None: the paper's default).

    ``gamma_psi_scale`` multiplies the default rates of psi (0 holds the
    bounds fixed at psi0); ``gamma_psi_all`` gives every channel the same
    rate instead; ``psi0_learned`` starts psi at (and leaks it towards) the
    psi the default run ends with; ``frozen`` sets every network's rate to
    0, so that nothing is learned (the control experiment).
    """

    key: str
    what: str
    sigma: float = None
    eps: float = None
    gamma_psi_scale: float = 1.0
    gamma_psi_all: float = None
    psi0_learned: bool = False
    sliding: str = "exact"
    frozen: bool = False

    def __post_init__(self):
        for name in ("key", "what"):
            if not isinstance(getattr(self, name), str) or not getattr(self, name):
                raise TypeError(f"{name}: expected a non-empty string; received "
                                f"{getattr(self, name)!r}")
        for name, what, strict in (("sigma", "None or a number >= 0", False),
                                   ("eps", "None or a number > 0", True),
                                   ("gamma_psi_scale", "a number >= 0", False),
                                   ("gamma_psi_all", "None or a number >= 0", False)):
            value = getattr(self, name)
            if value is not None or name == "gamma_psi_scale":
                real_scalar(value, name, what, low=0.0, strict=strict)
        for name in ("psi0_learned", "frozen"):
            flag(getattr(self, name), name)
        if self.sliding not in ("exact", "smooth"):
            raise ValueError(f"sliding: expected 'exact' or 'smooth'; received "
                             f"{self.sliding!r}")

    @property
    def adaptive(self):
        """psi adapts (28), as in the paper, rather than being held at psi0."""
        return self.gamma_psi_all is not None or self.gamma_psi_scale > 0

    def params(self, ctrl, learned_psi):
        """The params overrides of this case for controller ``ctrl``."""
        p = {}
        for key in ("sigma", "eps"):
            if getattr(self, key) is not None:
                p[ctrl.param(key)] = getattr(self, key)
        gamma = np.asarray(ctrl.params[ctrl.param("gamma_psi")], float)
        if self.gamma_psi_all is not None:
            p[ctrl.param("gamma_psi")] = np.full_like(gamma, self.gamma_psi_all)
        elif self.gamma_psi_scale != 1.0:
            p[ctrl.param("gamma_psi")] = self.gamma_psi_scale * gamma
        if self.psi0_learned:
            p[ctrl.param("psi0")] = np.array(learned_psi, float)
        if self.frozen:
            p.update({ctrl.param(f"rate_{nm}"): 0.0 for nm in ctrl.network_names})
        return p


CASES = (
    Case("default", "the paper's law, default settings"),
    Case("sigma=0.1", "leakage sigma = 0.1", sigma=0.1),
    Case("sigma=0.3", "leakage sigma = 0.3", sigma=0.3),
    Case("eps=5", "boundary layer eps = 5", eps=5.0),
    Case("eps=20", "boundary layer eps = 20", eps=20.0),
    Case("gamma_psi x10", "psi learns and leaks 10 times faster", gamma_psi_scale=10.0),
    Case("gamma_psi x100", "psi learns and leaks 100 times faster", gamma_psi_scale=100.0),
    Case("gamma_psi=10", "every psi leaks in 10 s (gamma_psi = 10 on every channel)",
         gamma_psi_all=10.0),
    Case("smooth", "the smooth variant, sliding='smooth'", sliding="smooth"),
    Case("psi0=learned", "psi0 = the default run's final psi, adapting", psi0_learned=True),
    Case("psi0=learned, gamma_psi x100", "psi0 = the default run's final psi, 100 times "
         "faster leakage", psi0_learned=True, gamma_psi_scale=100.0),
    Case("fixed, eps=0.5", "psi held at the default run's final psi (gamma_psi = 0)",
         psi0_learned=True, gamma_psi_scale=0.0),
    Case("fixed, eps=5", "psi held at the default run's final psi, eps = 5",
         psi0_learned=True, gamma_psi_scale=0.0, eps=5.0),
    Case("fixed, eps=20", "psi held at the default run's final psi, eps = 20",
         psi0_learned=True, gamma_psi_scale=0.0, eps=20.0),
    Case("default, frozen", "the paper's law, networks frozen (control)", frozen=True),
    Case("fixed, eps=5, frozen", "fixed psi, eps = 5, networks frozen (control)",
         psi0_learned=True, gamma_psi_scale=0.0, eps=5.0, frozen=True),
    Case("fixed, eps=20, frozen", "fixed psi, eps = 20, networks frozen (control)",
         psi0_learned=True, gamma_psi_scale=0.0, eps=20.0, frozen=True),
)

#: The cases of ``--fast``: the default, the fixed bounds with a wide layer, their controls.
FAST_CASES = ("default", "fixed, eps=20", "default, frozen", "fixed, eps=20, frozen")


def _case_entry(case, ex, learned_psi, budget):
    """Run one case; its record (the measures, or why it failed)."""
    params = case.params(ex.ctrl, learned_psi)
    entry = {"key": case.key, "what": case.what, "case": asdict(case),
             "adaptive": case.adaptive, "frozen": case.frozen, "control_of": _twin(case),
             "params": {k: np.asarray(v).tolist() for k, v in params.items()}}
    X0 = closed_loop_initial_state(ex.clsys, ex.X0[:ex.plant.nstates], params)
    try:
        resp, info = simulate(ex.clsys, ex.timepts, ex.inputs, X0, params=params,
                              solver=ex.solver, domain="raise", max_evaluations=budget)
    except SimulationError as exc:
        return {**entry, "success": False, "error": str(exc)}
    m = case_measures(ex, resp, params)
    first, third = m["windows"][0]["share"], m["last_third"]["share"]
    return {**entry, "success": True, "rhs_evaluations": int(info["rhs_evaluations"]),
            "engine": info["engine"], "leak_time_s": _leak_times(ex.ctrl, params), **m,
            "trend": trend(first, third),
            "change": None if first is None or third is None else third / first,
            "psi_end": ex.ctrl.psi(resp)[..., -1].tolist()}


def _twin(case):
    """The key of the case that ``case`` is the frozen-network control of (or None)."""
    if not case.frozen:
        return None
    same = {**asdict(case), "key": None, "what": None, "frozen": False}
    return next((c.key for c in CASES if {**asdict(c), "key": None, "what": None} == same),
                None)


def _leak_times(ctrl, params):
    """``1 / (sigma gamma_psi)`` of psi's f channels and of its slowest multiplier channel
    (None: no leakage)."""
    P = ctrl.law.parse_params({**ctrl.params, **params})
    rate = P["sigma"] * P["gamma_psi"]

    def time(r):
        return float(1.0 / r) if r > 0 else None
    return {"f": time(rate[:, 0].min()), "g": time(rate[:, 1:].min())}


def run_study(fast=False, T=60.0, echo=print):
    """Run every case of the study on the paper's example; a JSON-ready dict.

    Parameters
    ----------
    fast : bool
        Only the cases :data:`FAST_CASES` (the default, the fixed bounds with
        a wide boundary layer, and both with the networks frozen).
    T : float
        Final time in s (the paper: 60), at least two windows.
    echo : callable or None
        Reports each case as it finishes (None: silent).

    Returns
    -------
    dict
        ``definition`` and ``paper_claim``; ``T``, ``fast``, ``solver``;
        ``learned_psi``: psi at the end of the default run (the psi0 of the
        cases that start from it); ``cases``: one record per case (its
        params, the measures of :func:`case_measures`, ``trend``, ``change``
        = last third's share / first window's, ``psi_end``; or ``success``
        False and ``error``); ``falls``, ``grows``, ``flat``: the case keys.
    """
    fast = flag(fast, "fast")
    if echo is not None and not callable(echo):
        raise TypeError(f"echo: expected a callable (e.g. print) or None; received {echo!r}")
    T = final_time(T)
    if T <= WINDOW:
        raise ValueError(f"T: expected a final time above one window ({WINDOW:g} s), so that "
                         f"the share can change between windows; received {T!r}")
    cases = [c for c in CASES if not fast or c.key in FAST_CASES]
    examples = {s: paper_example(T=T, sliding=s) for s in {c.sliding for c in cases}}
    budget = STUDY_EVALUATIONS_PER_SECOND * int(np.ceil(T))
    default = _case_entry(CASES[0], examples["exact"], None, budget)
    if not default["success"]:
        raise RuntimeError(f"the default run of the paper's example failed: "
                           f"{default['error']}")
    learned = np.maximum(default["psi_end"], 0.0).tolist()     # psi0 must be >= 0
    out = []
    for case in cases:
        entry = default if case is CASES[0] else _case_entry(case, examples[case.sliding],
                                                             learned, budget)
        out.append(entry)
        if echo is not None:
            echo(_case_line(entry))
    by = {w: [c["key"] for c in out if c.get("trend") == w] for w in ("falls", "grows", "flat")}
    return {"definition": DEFINITION,
            "paper_claim": PAPER_CLAIM, "window_s": WINDOW, "flat_band": FLAT_BAND,
            "T": T, "fast": bool(fast), "solver": dict(examples["exact"].solver),
            "learned_psi": learned, "cases": out, **by}


def _case_line(c):
    if not c["success"]:
        return f"{c['key']:>30s}: failed: {c['error']}"
    w0, w3 = c["windows"][0], c["last_third"]
    return (f"{c['key']:>30s}: share {_g(w0['share'])} -> {_g(w3['share'])} ({c['trend']}); "
            f"psi_g {_g(w0['psi_g'])} -> {_g(w3['psi_g'])}, tanh_g {_g(w0['tanh_g'])} -> "
            f"{_g(w3['tanh_g'])}; needed {_g(w0['needed_share'])} -> "
            f"{_g(w3['needed_share'])}; |e| last third {_g(c['rms_error_last_third'])}")


# -- the paragraph of docs/paper_example.md, from the committed result -------------------------------

def _keys(keys):
    return ", ".join(f"`{k}`" for k in keys) if keys else "none"


def _g(v, fmt=".3g"):
    """A number for the text: 3 significant digits, ``1e7`` rather than ``1e+07``; None: '-'."""
    return "-" if v is None else format(v, fmt).replace("e+0", "e").replace("e+", "e")


def _row(c):
    if not c["success"]:
        return f"| `{c['key']}` | {c['what']} | failed: {c['error']} | | | | | | |"
    w0, w3 = c["windows"][0], c["last_third"]
    return (f"| `{c['key']}` | {c['what']} | {_g(w0['share'])} | {_g(w3['share'])} | "
            f"{c['trend']} | {_g(w0['psi_g'])} -> {_g(w3['psi_g'])} | "
            f"{_g(w0['tanh_g'], '.2f')} -> {_g(w3['tanh_g'], '.2f')} | "
            f"{_g(w0['needed_share'])} -> {_g(w3['needed_share'])} | "
            f"{_g(c['rms_error_last_third'])} |")


def _why_default(d):
    w0, w3 = d["windows"][0], d["last_third"]
    rises = "rises" if w3["psi_g"] > w0["psi_g"] else "does not rise"
    improve = ("The networks do improve" if w3["needed_share"] < w0["needed_share"]
               else "The networks do not improve")
    return (f"Why: psi's multiplier channels make {w3['multiplier_fraction']:.0%} of the "
            f"sliding term over the last third, and u_s is about M^-1 psi_g tanh_g |u_ce| "
            f"(psi_g: RMS of the norm of psi's multiplier channels; tanh_g: their "
            f"|q|-weighted |tanh(s q / eps)|, 1 when saturated). psi_g {rises} from "
            f"{_g(w0['psi_g'])} in the first 10 s to {_g(w3['psi_g'])} over the last third: "
            f"it leaks at sigma gamma_psi, a time constant of {_g(d['leak_time_s']['g'])} s, "
            f"towards psi0 + s q tanh(s q / eps) / sigma, which is {_g(w3['psi_g_target'])} "
            f"over the last third; tanh_g goes from {w0['tanh_g']:.2f} to "
            f"{w3['tanh_g']:.2f}. {improve}: the share the sliding term would need to cancel "
            f"their remaining model error exactly goes from {_g(w0['needed_share'])} to "
            f"{_g(w3['needed_share'])}.")


def _where_it_falls(result, ok):
    adaptive = [c for c in ok if c["adaptive"] and not c["frozen"]]
    adaptive_falls = [c["key"] for c in adaptive if c["trend"] == "falls"]
    falls = [c for c in ok if c["trend"] == "falls"]
    text = (f"Of the {len(adaptive)} settings tried in which psi adapts as in the paper and "
            f"the networks learn, the share falls in {_keys(adaptive_falls)}. Over all "
            f"settings it falls in {_keys([c['key'] for c in falls])}, grows in "
            f"{_keys(result['grows'])} and stays flat (within {result['flat_band']:.0%}) in "
            f"{_keys(result['flat'])}.")
    if falls and all(not c["adaptive"] and c["last_third"]["tanh_g"] < c["windows"][0]["tanh_g"]
                     for c in falls):
        text += (" Where it falls, psi is held fixed (gamma_psi = 0) and tanh_g falls: the "
                 "boundary layer is wide enough for tanh(s q / eps) to leave saturation as "
                 "s shrinks.")
    controls = [(c, twin) for c in falls for twin in ok if twin["control_of"] == c["key"]]
    if controls:
        text += " With the networks frozen (the controls), " + "; ".join(
            f"`{twin['key']}` {TREND_VERB[twin['trend']]} (x{_g(twin['change'], '.2f')} from "
            f"the first 10 s to the last third, against x{_g(c['change'], '.2f')} for "
            f"`{c['key']}` with them learning)" for c, twin in controls) + "."
    failed = [c["key"] for c in result["cases"] if not c["success"]]
    if failed:
        text += f" Failed (the JSON says why): {_keys(failed)}."
    if adaptive and not adaptive_falls:
        text += (" So the claim does not hold for the paper's law with adaptive bounds (28) "
                 "in any setting tried")
        if falls and all(not c["adaptive"] for c in falls):
            text += "; it holds only for bounds held fixed, with a wide boundary layer"
        text += "."
    return text


def sliding_share_markdown(result):
    """The paragraphs and table on the paper's third claim, from :func:`run_study`.

    Every number and every verdict comes from ``result`` (the committed
    ``docs/results/sliding_share.json``).
    """
    ok = [c for c in result["cases"] if c["success"]]
    d = next(c for c in ok if c["key"] == "default")
    t3 = d["last_third"]
    shares = ", ".join(f"{w['share']:.3f} in [{w['start']:g}, {w['end']:g}] s"
                       for w in d["windows"])
    verdict = "reproduced" if d["trend"] == "falls" else "not reproduced"
    out = [f"Section 4 of the paper says that {result['paper_claim']}. With the default "
           f"settings the sliding mode's share of the control ({result['definition']}) is "
           f"{shares}, and {t3['share']:.3f} over the last third [{t3['start']:g}, "
           f"{t3['end']:g}] s: it {TREND_VERB[d['trend']]}, so the claim is **{verdict}**.",
           "", _why_default(d), "", _where_it_falls(result, ok), "",
           "| setting | what | share, first 10 s | share, last third | trend | psi_g | "
           "tanh_g | needed share | tracking error, last third |",
           "|---|---|---|---|---|---|---|---|---|"]
    out += [_row(c) for c in result["cases"]]
    return "\n".join(out) + "\n"
