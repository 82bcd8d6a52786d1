"""The example notebook runs top to bottom in a real Jupyter kernel (issue 16: the Python API).

The kernel is this interpreter (a ``python3`` kernel spec written to a temporary JUPYTER_PATH,
so a user-level spec pointing at another Python cannot interfere); ``PYTHONPATH`` is inherited,
so the notebook imports the auvcli under test.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path

import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = Path(__file__).resolve().parents[2]
NOTEBOOK = ROOT / "examples" / "quickstart.ipynb"


def _kernel_spec(folder: Path) -> None:
    spec = folder / "kernels" / "python3"
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "Python 3 (auvcli tests)", "language": "python"}))


def test_quickstart_notebook_executes(tmp_path, monkeypatch):
    _kernel_spec(tmp_path / "jupyter")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    work = tmp_path / "work"  # no auvcli.toml there: the notebook uses the shipped paper config
    work.mkdir()
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=240,
                                     resources={"metadata": {"path": str(work)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "\n".join(o.get("text", "") if "text" in o else o.get("data", {}).get("text/plain", "") for o in outputs)
    # the stages ran: the config line, the StateSpace, the design table and the simulation table
    assert "shipped" in text and "StateSpace" in text and "switching_gain" in text and "settling_time_s" in text
    assert any("image/png" in o.get("data", {}) for o in outputs), "the plot cell produced a figure"


def test_notebook_is_stored_without_outputs():
    nb = nbformat.read(NOTEBOOK, as_version=4)
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in nb.cells if c.cell_type == "code")


@pytest.mark.slow
def test_your_controller_notebook_flies_and_refiles_the_example_law(tmp_path, monkeypatch):
    """examples/your_controller.ipynb (issue 25 item 4), run where it sits beside heading_pd.py: it flies the
    example law compiled, edits its copy (kd 6 -> 12, in a temporary folder) and flies the edited law, and plots;
    the edit changes the numbers (the edited file is loaded again, not the first one's kernel)."""
    _kernel_spec(tmp_path / "jupyter")
    monkeypatch.setenv("JUPYTER_PATH", str(tmp_path / "jupyter"))
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    work = tmp_path / "examples"
    work.mkdir()
    (work / "heading_pd.py").write_bytes((ROOT / "examples" / "heading_pd.py").read_bytes())
    nb = nbformat.read(ROOT / "examples" / "your_controller.ipynb", as_version=4)
    assert all(not c.get("outputs") and c.get("execution_count") is None for c in nb.cells if c.cell_type == "code")
    client = nbclient.NotebookClient(nb, kernel_name="python3", timeout=300,
                                     resources={"metadata": {"path": str(work)}})
    client.execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "\n".join(o.get("text", "") if "text" in o else o.get("data", {}).get("text/plain", "") for o in outputs)
    assert text.count("flown by: numba-compiled-loop") == 2, text
    # trial #20: the edited copy lives in a temporary folder; nothing is left beside the notebook (untracked in a clone)
    assert sorted(p.name for p in work.iterdir()) == ["heading_pd.py"]
    rows = [ln.split() for ln in text.splitlines() if ln.startswith("HeadingPD kd")][:2]  # settling, overshoot ...
    assert len(rows) == 2 and rows[0][3:] != rows[1][3:], rows  # the edited law flew
    assert any("image/png" in o.get("data", {}) for o in outputs), "the plot cell produced a figure"
