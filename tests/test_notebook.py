"""The notebook tour runs headless, every cell, on this environment's Python (nbclient + ipykernel)."""

import json
import sys
from pathlib import Path

import nbformat
import pytest
from meshcat_replay import objects, replay_commands
from nbclient import NotebookClient

pytestmark = pytest.mark.slow     # a Jupyter kernel runs the whole tour: Drake episodes, replay, figures

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "tour.ipynb"
KERNEL = "wrt-drake-tests"


def _kernel_spec(folder: Path) -> Path:
    """A kernel spec that runs this very interpreter (the venv's), whatever kernels the machine has."""
    spec = folder / "kernels" / KERNEL
    spec.mkdir(parents=True)
    (spec / "kernel.json").write_text(json.dumps({
        "argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
        "display_name": "wrt-drake (tests)", "language": "python"}))
    return folder


def test_the_tour_notebook_runs_every_cell(tmp_path, monkeypatch):
    monkeypatch.setenv("JUPYTER_PATH", str(_kernel_spec(tmp_path / "jupyter")))
    monkeypatch.setenv("IPYTHONDIR", str(tmp_path / "ipython"))
    monkeypatch.setenv("WRT_DRAKE_TOUR_OUT", str(tmp_path / "out"))
    monkeypatch.delenv("MPLBACKEND", raising=False)      # the kernel's inline backend draws the figure
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    client = NotebookClient(notebook, kernel_name=KERNEL, timeout=900, allow_errors=False,
                            resources={"metadata": {"path": str(tmp_path)}})
    client.execute()      # raises CellExecutionError naming the cell if any cell fails

    outputs = [output for cell in notebook.cells if cell.cell_type == "code" for output in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    kinds = {mime for o in outputs if o.output_type == "display_data" for mime in o.data}
    assert {"image/svg+xml", "image/png", "text/html"} <= kinds      # the diagram, the marginals, the replay
    text = "".join(o.get("text", "") for o in outputs if o.output_type == "stream")
    assert "rrg-info: " in text and "grasped" in text
    svg = next(o.data["image/svg+xml"] for o in outputs if o.output_type == "display_data"
               and "image/svg+xml" in o.data)
    assert "name=belief_estimator" in svg and "name=decision_procedure" in svg
    replay = tmp_path / "out" / "tour_replay.html"
    html = replay.read_text()
    assert replay.stat().st_size > 100_000 and "<iframe" in "".join(
        o.data.get("text/html", "") for o in outputs if o.output_type == "display_data")
    drawn = objects(replay_commands(html))
    assert any(p.startswith("/drake/visualizer/box/object") for p in drawn)       # the box at its true pose
    assert "/wrt/map_ghost" in drawn and "/wrt/belief/update_0/heads" in drawn
    assert any(p.startswith("/wrt/contacts/action_0/") for p in drawn), sorted(p for p in drawn if "contacts" in p)
