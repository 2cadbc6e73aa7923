"""Every proof-checking notebook executes headless and asserts its claims; tampering makes it fail."""
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient
from nbclient.exceptions import CellExecutionError

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
ALL = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))


def run_notebook(path: Path, **params):
    """Execute ``path`` with the parameter cell's values overridden (papermill-style injection)."""
    nb = nbformat.read(path, as_version=4)
    cells = [c for c in nb.cells if "parameters" in c.metadata.get("tags", [])]
    assert len(cells) == 1, f"{path.name}: needs exactly one cell tagged 'parameters'"
    for key, value in params.items():
        assert f"{key} =" in cells[0].source, f"{path.name}: parameter {key} not in the parameters cell"
        cells[0].source += f"\n{key} = {value!r}"
    NotebookClient(nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    return nb


def test_one_notebook_per_proof_step():
    stems = [p.stem for p in ALL]
    assert stems == ["01_b0_and_kyp", "02_observer_uub", "03_predictor_identity", "04_closed_loop_uub",
                     "05_code_generation", "06_rigorous_constants"], stems


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_committed_without_outputs(path):
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs and cell.execution_count is None, f"{path.name} has stored outputs"


@pytest.mark.parametrize("path", ALL, ids=[p.stem for p in ALL])
def test_notebook_runs_and_asserts(path):
    run_notebook(path)


TAMPERING = [
    ("01_b0_and_kyp.ipynb", "wrong_b0", "b0 transfer identity fails"),
    ("02_observer_uub.ipynb", "slow_observer", "gain condition fails"),
    ("02_observer_uub.ipynb", "fill_startup", "(H2) hold start-up certificate fails"),
    ("03_predictor_identity.ipynb", "flip_sign", "predictor identity"),
    ("04_closed_loop_uub.ipynb", "shrink_radius", "leaves the certified tube"),
    ("05_code_generation.ipynb", "perturb_initial_state", "C and Python differ"),
    ("06_rigorous_constants.ipynb", "below_sup", "bound below a value the function reaches"),
]


@pytest.mark.parametrize("name,tamper,message", TAMPERING, ids=[t[0][:2] + "-" + t[1] for t in TAMPERING])
def test_tampering_fails_the_notebook(name, tamper, message):
    with pytest.raises(CellExecutionError) as info:
        run_notebook(NOTEBOOKS / name, TAMPER=tamper)
    assert message in str(info.value)
