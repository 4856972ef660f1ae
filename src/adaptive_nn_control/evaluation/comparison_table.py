"""The table of a comparison: its records, their markdown, CSV and JSON export, the verdict
in words and the overlay of the tracking errors."""

import csv
import io
import json

import numpy as np

from ..sim._table import json_value

__all__ = ["ComparisonTable", "verdict", "plot_overlay", "LABEL_COLUMNS", "LABELS"]

#: Columns of a table that are not metrics.
LABEL_COLUMNS = ("scenario", "controller", "success", "engine", "message")

#: The labels used in tables and files.
LABELS = ("neural", "lqr", "gainsched-lqr", "fixed-smc", "neural-no-sliding")


class ComparisonTable(list):
    """A list of records (dicts), with markdown, CSV and JSON export."""

    columns = ("scenario", "controller", "success", "rms_error_last_third", "rms_error",
               "iae", "ise", "itae", "peak_error", "control_energy", "peak_control",
               "chattering_index",
               "settling_time", "rhs_evaluations", "engine", "wall_time_s", "message")

    def to_markdown(self):
        cols = [c for c in self.columns if c != "message"]
        out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
        for r in self:
            out.append("| " + " | ".join(_fmt(r.get(c)) for c in cols) + " |")
        failed = [r for r in self if not r["success"]]
        if failed:
            out.append("")
            for r in failed:
                out.append(f"- {r['controller']} / {r['scenario']} failed: {r['message']}")
        return "\n".join(out) + "\n"

    def to_csv(self):
        buf = io.StringIO()
        w = csv.DictWriter(buf, fieldnames=list(self.columns), extrasaction="ignore")
        w.writeheader()
        for r in self:
            w.writerow({c: r.get(c) for c in self.columns})
        return buf.getvalue()

    def to_json(self):
        """The records as strict JSON, non-finite numbers as null like a sweep's table (a run
        that never settles has ``settling_time`` inf; JSON has no inf)."""
        rows = [{k: json_value(v) for k, v in r.items()} for r in self]
        return json.dumps(rows, indent=2, default=_json_default, allow_nan=False)


def verdict(table, metric="rms_error_last_third", subject="neural", rivals=None):
    """Plain-words ranking per scenario: where ``subject`` wins and where it loses.

    ``rivals`` (labels) restricts the field to ``subject`` and those
    controllers; None ranks all of them. Returns markdown bullets.
    """
    if not isinstance(metric, str):
        raise TypeError(f"metric: expected a column name; received {metric!r}")
    missing = [r.get("controller") for r in table if r.get("success") and metric not in r]
    if missing:
        raise ValueError(f"metric: {metric!r} is not a metric of the table; expected one of "
                         f"{[c for c in ComparisonTable.columns if c not in LABEL_COLUMNS]}")
    lines = []
    for sc in dict.fromkeys(r["scenario"] for r in table):
        ok = sorted((r for r in table if r["scenario"] == sc and r["success"]
                     and (rivals is None or r["controller"] in (subject, *rivals))),
                    key=lambda r: r[metric])
        mine = next((r for r in ok if r["controller"] == subject), None)
        if not ok or mine is None:
            lines.append(f"- {sc}: {subject} has no successful run")
            continue
        rank = ok.index(mine) + 1
        best = ok[0]
        if best is mine:
            runner = ok[1] if len(ok) > 1 else None
            tail = (f", {runner[metric] / mine[metric]:.2g}x better than the next, "
                    f"{runner['controller']} ({runner[metric]:.3g})") if runner else ""
            lines.append(f"- {sc}: **{subject} wins** ({metric} {mine[metric]:.3g}{tail})")
        else:
            lines.append(f"- {sc}: {subject} **loses**, rank {rank} of {len(ok)} "
                         f"({mine[metric]:.3g}); best is {best['controller']} "
                         f"({best[metric]:.3g}, {mine[metric] / best[metric]:.2g}x smaller)")
    return lines


def _fmt(v):
    if isinstance(v, bool):
        return "yes" if v else "**no**"
    if isinstance(v, float):
        return f"{v:.4g}"
    return "" if v is None else str(v)


def _json_default(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return str(v)


def _export(table):
    return ComparisonTable({k: v for k, v in r.items() if not k.startswith("_")} for r in table)


def plot_overlay(table, scenario, ax=None):
    """Tracking error |e(t)| of every controller in one scenario, overlaid."""
    if ax is None:
        import matplotlib.pyplot as plt
        _, ax = plt.subplots(figsize=(8, 4))
    for r in table:
        if r["scenario"] == scenario and r["success"]:
            ax.semilogy(r["_time"], np.linalg.norm(r["_error"], axis=0) + 1e-12,
                        label=r["controller"], lw=1.2)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("|e|")
    ax.set_title(f"Tracking error, scenario {scenario}")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    return ax
