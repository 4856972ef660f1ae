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
