"""Import hygiene: ``import robustctl`` pulls in no scenario, Dask or pyarrow; no module but the CLI picks a
matplotlib backend (scenario figures use the object API)."""
import subprocess
import sys

CHECK = ("import robustctl, sys; print(sorted(m for m in sys.modules if m.startswith(('dask', 'distributed', "
         "'pyarrow', 'robustctl.scenarios', 'matplotlib.pyplot', 'xarray', 'control'))))")


def _run(code):
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout.strip()


def test_import_robustctl_is_lean():
    assert _run(CHECK) == "[]"


def test_scenarios_choose_no_backend():
    out = _run("import matplotlib, sys; before = matplotlib.rcParams._get_backend_or_none(); "
               "from robustctl.scenarios import registry; [registry.get(n) for n in registry.names()]; "
               "import robustctl.scenarios.plotting as p; fig, ax = p.plt.subplots(1, 2); "
               "print(before == matplotlib.rcParams._get_backend_or_none(), 'matplotlib.pyplot' in sys.modules)")
    assert out == "True False"
