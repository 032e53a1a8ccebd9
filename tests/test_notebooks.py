"""Execute every notebook in notebooks/ (code cells in order) with small settings.

The cells run in one namespace in a temporary working directory with ``SEISLIQ_SMALL=1``
and the Agg backend; a cell that raises fails the test. IPython magics (lines starting with
``%`` or ``!``) are skipped: the notebooks must not depend on them.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[1] / "notebooks").glob("*.ipynb"))


def _code(cell: dict) -> str:
    src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
    return "\n".join(line for line in src.splitlines() if not line.lstrip().startswith(("%", "!")))


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.name for p in NOTEBOOKS])
def test_notebook_executes(path, tmp_path, monkeypatch):
    import matplotlib.pyplot as plt

    monkeypatch.setenv("SEISLIQ_SMALL", "1")
    monkeypatch.chdir(tmp_path)
    nb = json.loads(path.read_text(encoding="utf-8"))
    namespace: dict = {"__name__": "__notebook__", "__file__": str(path)}
    for i, cell in enumerate(nb["cells"]):
        if cell.get("cell_type") != "code":
            continue
        try:
            exec(compile(_code(cell), f"{path.name}[cell {i}]", "exec"), namespace)
        finally:
            plt.close("all")


def test_run_notebook_script(tmp_path, monkeypatch, capsys):
    """notebooks/run_notebook.py runs a notebook's full settings outside Jupyter (the theory
    tour prints the paper's 3 m sinking of a six-floor building, section 7.2)."""
    import importlib.util

    import matplotlib.pyplot as plt

    script = NOTEBOOKS[0].parent / "run_notebook.py"
    spec = importlib.util.spec_from_file_location("run_notebook", script)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("SEISLIQ_SMALL", "1")
    assert mod.main([]) == 2
    try:
        assert mod.main([str(NOTEBOOKS[0].parent / "theory_tour.ipynb")]) == 0
    finally:
        plt.close("all")
    assert "sinking = 3.05 m" in capsys.readouterr().out
