"""Judging a run: metrics, comparisons on equal terms, Pareto fronts, sliding shares, plots.

``metrics`` (tracking, effort, chattering; of arrays or of a response),
``compare`` (scenarios x controllers: one run, the whole comparison),
``specs`` (the scenario and controller spec types), ``comparison_table``
(the comparison table, its exports, verdict and overlay plot),
``effort_matched`` (every controller swept along its aggressiveness knob,
verdicts at equal effort), ``pareto`` (fronts), ``share`` (the sliding
term's share of the control, by window), ``plotting`` (figures).
"""
