"""Run a notebook's code cells in order, outside Jupyter, with its full settings.

    python notebooks/run_notebook.py notebooks/dem_convergence.ipynb

The same execution as tests/test_notebooks.py (one namespace, IPython magics skipped, the Agg
backend), without ``SEISLIQ_SMALL``: the notebooks' full studies. Environment variables a
notebook reads (``SEISLIQ_RERUN``) pass through.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__, file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    path = Path(argv[0]).resolve()
    os.environ.pop("SEISLIQ_SMALL", None)
    nb = json.loads(path.read_text(encoding="utf-8"))
    ns: dict = {"__name__": "__notebook__", "__file__": str(path)}
    for i, cell in enumerate(nb["cells"]):
        if cell.get("cell_type") != "code":
            continue
        src = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
        src = "\n".join(ln for ln in src.splitlines() if not ln.lstrip().startswith(("%", "!")))
        exec(compile(src, f"{path.name}[cell {i}]", "exec"), ns)
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
