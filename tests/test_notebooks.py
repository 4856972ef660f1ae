"""Every lab is also a notebook: its percent-format source, converted by jupytext and
executed by nbclient in a fresh kernel, runs in its fast mode and writes its figure."""

import pathlib

import jupytext
import nbclient
import pytest

#: Each lab is run again as a notebook: the format's check, long, in make test-slow.
pytestmark = pytest.mark.slow

from adaptive_nn_control.commands.labs import FAST_ENV, OUT_ENV

EXAMPLES = pathlib.Path(__file__).parent.parent / "examples"
LABS = sorted(EXAMPLES.glob("lab_*.py"))


def test_there_are_labs():
    assert len(LABS) >= 7


@pytest.mark.parametrize("path", LABS, ids=lambda p: p.stem)
def test_each_lab_executes_as_a_notebook(path, tmp_path, monkeypatch):
    nb = jupytext.read(path)
    kinds = {cell.cell_type for cell in nb.cells}
    assert kinds == {"code", "markdown"}, kinds        # percent cells, both kinds
    # the kernel inherits the environment: the fast mode, the figures' folder, no display
    monkeypatch.setenv(FAST_ENV, "1")
    monkeypatch.setenv(OUT_ENV, str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(EXAMPLES)}})
    client.execute()
    outputs = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                      for o in c.get("outputs", []))
    assert "Claim:" in outputs
    assert list(tmp_path.glob("*.png")), outputs[-2000:]
