import doctest
from pathlib import Path

import importlib

sim = importlib.import_module("robustctl.engine.simulate")

ROOT = Path(__file__).resolve().parents[1]


def test_simulate_docstring_example():
    res = doctest.testmod(sim, verbose=False)
    assert res.attempted > 0 and res.failed == 0


def test_readme_commands_and_ci_agree():
    readme = (ROOT / "README.md").read_text()
    assert "robustctl reproduce" in readme.split("<!-- main-command -->")[1].splitlines()[1]
    test_cmd = readme.split("<!-- test-command -->")[1].splitlines()[1].strip()
    assert "pytest" in test_cmd
    assert "test-command" in (ROOT / ".ci" / "run").read_text()
