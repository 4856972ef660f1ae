"""The README's generated blocks: every figure in them comes from a committed result file.

Each block sits between two markers in ``README.md``,
``<!-- NAME: written by python -m adaptive_nn_control readme -->`` and
``<!-- end of NAME -->``, and is rendered from files in ``docs/results/``
(written by the package's own commands: ``bench --json``, ``compare --json``,
the sliding-share study). ``python -m adaptive_nn_control readme`` rewrites
every block; ``tests/test_readme.py`` fails when the README and the files
disagree.
"""

import json
import pathlib

from .output import UsageError, atomic_write_text

__all__ = ["BLOCKS", "render", "check_markers", "replace_block", "update", "start_marker", "end_marker",
           "comparison_verdict_markdown", "single_tuning_markdown"]

COMMAND = "python -m adaptive_nn_control readme"


def start_marker(name):
    return f"<!-- {name}: written by {COMMAND} -->"


def end_marker(name):
    return f"<!-- end of {name} -->"


def _load(root, name):
    path = pathlib.Path(root) / "docs" / "results" / name
    if not path.is_file():
        raise UsageError(f"root: expected the result file {path} (committed in the project; "
                         f"run {COMMAND} in the project's folder); received {str(root)!r}, "
                         f"which has no such file")
    with open(path) as fh:
        return json.load(fh)


# -- the comparison ----------------------------------------------------------------

_RIVALS = ("lqr", "gainsched-lqr", "fixed-smc", "neural-smooth", "neural-no-sliding")
_EFFORTS = {"control_energy": "energy", "peak_control": "peak \\|u\\|",
            "chattering_index": "chattering"}


def _factor(v):
    """A factor to two significant figures, without an exponent: 0.85, 3.2, 45, 2200."""
    v = float(f"{v:.2g}")
    return f"{v:g}" if v < 100 else f"{v:.0f}"


def _span(lo, hi):
    """``"3.2-11x"``; ``"up to 1.1x"`` when the low end is a tie (at most 1.05)."""
    a, b = _factor(lo), _factor(hi)
    if a == b:
        return f"{a}x"
    return f"up to {b}x" if lo <= 1.05 else f"{a}-{b}x"


def _cell(v, subject="neural", rival=None):
    """A verdict in a few words: who tracks better at equal effort, by how much."""
    out, lo, hi = v["outcome"], v.get("ratio_min"), v.get("ratio_max")
    rival = v["rival"] if rival is None else rival

    if out == "a better":
        return f"**{subject}** {_span(max(1.0, 1 / hi), 1 / lo)}"
    if out == "b better":
        return f"{rival} {_span(max(1.0, lo), hi)}"
    if out == "tie":
        return "tie"
    if out == "cross":
        return f"cross ({_factor(1 / lo)}x / {_factor(hi)}x)"
    return {"a dominates": f"**{subject}** dominates", "b dominates": f"{rival} dominates",
            "disjoint": "no common range"}.get(out, out)


def comparison_verdict_markdown(result):
    """The README's verdict tables, one per study, from ``docs/results/compare.json``."""
    out = []
    for name, st in result["studies"].items():
        rivals = [r for r in _RIVALS if r in st["controllers"]]
        out.append(f"**{name}** ({st['description']}; T = {st['T']:g} s):\n")
        out.append("| scenario | at equal | " + " | ".join(rivals) + " |")
        out.append("|---|---|" + "---|" * len(rivals))
        for sc, srec in st["scenarios"].items():
            for eff, words in _EFFORTS.items():
                by_rival = {v["rival"]: v for v in srec["verdict"][eff]}
                cells = [_cell(by_rival[r]) if r in by_rival else "" for r in rivals]
                out.append(f"| {sc} | {words} | " + " | ".join(cells) + " |")
        sched = [(sc, eff, srec["schedule_vs_lqr"][eff]) for sc, srec in st["scenarios"].items()
                 for eff in _EFFORTS if eff in srec.get("schedule_vs_lqr", {})]
        if sched:
            wide = {eff: v for sc, eff, v in sched if sc == "wide-range"}
            if wide:
                out.append("\nGain scheduling against LQR in wide-range: " + "; ".join(
                    f"at equal {_EFFORTS[eff].replace(chr(92), '')} "
                    f"{_cell(v, 'gainsched-lqr', 'lqr')}"
                    for eff, v in wide.items()) + ".")
        g = st.get("guarantee") or {}
        if "error" in g:
            out.append(f"\nUltimate bound (30): not computed ({g['error']}).")
        elif "exact" in g and "smooth" in g:
            e, s = g["exact"], g["smooth"]
            out.append(f"\nUltimate bound (30) at the nominal tuning: mu = {e['mu']:.4g} "
                       f"(paper-exact), {s['mu']:.4g} (smooth, delta = {s['delta']:g}: its "
                       f"residual {s['residual']:.3g} a posteriori, against lambda = "
                       f"{e['lambda']:.3g}); c = {e['c']:.3g}.")
        failed = sum(len(s["failed"]) for s in st["scenarios"].values())
        out.append(f"\n{st['distinct_runs']} runs, {failed} failed.\n")
    return "\n".join(out)


def single_tuning_markdown(result):
    """Every controller at its nominal tuning (level 1): RMS |e| over the last third."""
    ctrls = []
    for st in result["studies"].values():
        ctrls += [c for c in st["controllers"] if c not in ctrls]
    out = ["| study | scenario | " + " | ".join(ctrls) + " |", "|---|---|" + "---|" * len(ctrls)]
    for name, st in result["studies"].items():
        for sc, srec in st["scenarios"].items():
            vals = [srec["single_tuning"].get(c) for c in ctrls]
            out.append(f"| {name} | {sc} | " + " | ".join(
                "failed" if v is None else f"{v:.2g}" for v in vals) + " |")
    return "\n".join(out) + "\n"


def _performance(root):
    from .bench import performance_table
    return performance_table(_load(root, "bench.json"), _load(root, "bench_before.json"))


def _sliding_share(root):
    from .sliding_share import sliding_share_markdown
    return sliding_share_markdown(_load(root, "sliding_share.json"))


#: name -> render(root): the README's generated blocks.
BLOCKS = {
    "performance table": _performance,
    "comparison verdict": lambda root: comparison_verdict_markdown(_load(root, "compare.json")),
    "single-tuning table": lambda root: single_tuning_markdown(_load(root, "compare.json")),
    "sliding-mode share": _sliding_share,
}


def render(name, root="."):
    """The text of block ``name`` from the result files under ``root``."""
    return BLOCKS[name](root).strip() + "\n"


def check_markers(text, name):
    """UsageError (a ValueError) unless ``text`` holds the markers of block ``name`` once
    each, in order."""
    start, end = start_marker(name), end_marker(name)
    if text.count(start) != 1 or text.count(end) != 1 or text.index(start) > text.index(end):
        raise UsageError(f"readme: expected the markers {start!r} and {end!r} once each, in "
                         f"this order")
    return text


def replace_block(text, name, body):
    """``text`` with the block ``name`` between its markers replaced by ``body``."""
    start, end = start_marker(name), end_marker(name)
    head, rest = check_markers(text, name).split(start, 1)
    _, tail = rest.split(end, 1)
    return head + start + "\n" + body + end + tail


def update(readme="README.md", root="."):
    """Rewrite every generated block of ``readme`` from the result files under ``root``.

    Every block is rendered before the file is written (atomically), so a
    missing result file or marker leaves ``readme`` as it was.
    """
    if not pathlib.Path(readme).is_file():
        raise UsageError(f"readme: expected the project's README.md (run {COMMAND} in the "
                         f"project's folder); received {str(readme)!r}, which is not a file")
    with open(readme) as fh:
        text = fh.read()
    for name in BLOCKS:
        text = replace_block(text, name, render(name, root))
    atomic_write_text(readme, text)
    return list(BLOCKS)
