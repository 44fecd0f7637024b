"""Execute a design-review notebook the way a reviewer opens it, against a results directory."""
import os
from pathlib import Path

import nbformat
from nbclient import NotebookClient

ROOT = Path(__file__).resolve().parents[2]


def execute_notebook(name: str, results_dir: Path, timeout_s: int = 900):
    """Run notebooks/<name> with HYDE_RESULTS=results_dir and HYDE_QUICK=1; return the executed
    notebook.  Fails if the committed notebook carries outputs or any cell raises."""
    nb = nbformat.read(ROOT / "notebooks" / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "commit the notebook without outputs"
    env = {"HYDE_RESULTS": str(results_dir), "HYDE_QUICK": "1"}
    old = {k: os.environ.get(k) for k in env}
    os.environ.update(env)
    try:
        NotebookClient(nb, timeout=timeout_s, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}}).execute()
    finally:
        for k, v in old.items():
            if v is None:
                os.environ.pop(k)
            else:
                os.environ[k] = v
    errors = [o for c in nb.cells for o in c.get("outputs", []) if o.get("output_type") == "error"]
    assert not errors, errors
    return nb


def images(nb) -> list:
    """The PNG outputs of an executed notebook."""
    return [o for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {})]
