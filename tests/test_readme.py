"""The README's usage example runs (on a shortened horizon) without warnings."""

import pathlib
import re
import warnings


def test_readme_usage_example_runs():
    text = (pathlib.Path(__file__).parent.parent / "README.md").read_text()
    code = re.findall(r"```python\n(.*?)```", text, re.S)[0]
    assert "np.linspace(0, 60, 6001)" in code
    code = code.replace("np.linspace(0, 60, 6001)", "np.linspace(0, 2, 201)")
    scope = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        exec(compile(code, "README.md", "exec"), scope)
    assert scope["resp"].success


def test_readme_sampled_data_example_runs():
    """The sampled-data loop of the README, on python-control itself (a shortened horizon)."""
    text = (pathlib.Path(__file__).parent.parent / "README.md").read_text()
    code = [c for c in re.findall(r"```python\n(.*?)```", text, re.S) if "sampled_plant" in c]
    assert len(code) == 1
    code = code[0]
    assert "np.arange(0, 60 + Ts / 2, Ts)" in code
    code = code.replace("np.arange(0, 60 + Ts / 2, Ts)", "np.arange(0, 1 + Ts / 2, Ts)")
    scope = {}
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        exec(compile(code, "README.md", "exec"), scope)
    resp = scope["resp"]
    assert resp.success and resp.time.size == 101
    import numpy as np
    assert np.all(np.isfinite(resp.states))
    # the tracking error shrinks within the second
    e = np.abs(resp.outputs[:2] - scope["xd"])
    assert e[:, -10:].max() < e[:, 0].max()


def test_readme_performance_table_is_the_committed_results():
    """The table is generated from docs/results/ (`bench --table`), never typed by hand."""
    import json

    from adaptive_nn_control.studies.bench import TABLE_END, TABLE_START, performance_table
    root = pathlib.Path(__file__).parent.parent
    text = (root / "README.md").read_text()
    now = json.loads((root / "docs/results/bench.json").read_text())
    before = json.loads((root / "docs/results/bench_before.json").read_text())
    block = text.split(TABLE_START, 1)[1].split(TABLE_END, 1)[0]
    assert block.strip() == performance_table(now, before).strip()
    assert now["quick"] is False and before["quick"] is False


def test_every_generated_readme_block_is_the_committed_results():
    """Each block between its markers is rendered from docs/results/ by `readme`, never typed."""
    from adaptive_nn_control.studies import readme
    root = pathlib.Path(__file__).parent.parent
    text = (root / "README.md").read_text()
    for name in readme.BLOCKS:
        start, end = readme.start_marker(name), readme.end_marker(name)
        assert text.count(start) == 1 and text.count(end) == 1, name
        block = text.split(start, 1)[1].split(end, 1)[0]
        assert block.strip() == readme.render(name, root).strip(), name


def test_the_comparison_result_file_is_a_full_run():
    """The committed compare.json is the default comparison (seven levels, every plant)."""
    import json

    from adaptive_nn_control.studies.setups import STUDIES
    from adaptive_nn_control.studies.setups.common import LEVELS
    root = pathlib.Path(__file__).parent.parent
    res = json.loads((root / "docs/results/compare.json").read_text())
    assert res["quick"] is False
    assert list(res["studies"]) == list(STUDIES)
    for st in res["studies"].values():
        assert all(c["levels"] == list(LEVELS) for c in st["controllers"].values())
        assert len(st["scenarios"]) == 4
