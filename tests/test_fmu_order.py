"""pythonfmu's in-process trap, measured in a fresh interpreter: a Python host that loads one of our FMUs
before it imports pythonfmu itself ends up with the FMU's bundled pythonfmu (a temporary folder, no FMI
binaries) as ``sys.modules['pythonfmu']``, so a later build finds no binary; importing the installed
pythonfmu first (what tests/conftest.py does for the session) keeps it.  The defect it caused here: every FMU
test of a module run after tests/test_turbine_cut.py skipped ("pythonfmu has no FMI binary")."""
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("pythonfmu", reason="pythonfmu is not installed")
pytest.importorskip("fmpy", reason="fmpy is not installed: no host")

ROOT = Path(__file__).resolve().parents[1]
FMU = ROOT / "build" / "DrivetrainGenerator.fmu"

PROBE = r"""
import sys
{first}
from fmpy import simulate_fmu
simulate_fmu({fmu!r}, stop_time=0.01, output_interval=0.01)
import pythonfmu
from pythonfmu.builder import FmuBuilder
print(pythonfmu.__file__)
print(FmuBuilder.has_binary())
"""


def _probe(first: str) -> list[str]:
    r = subprocess.run([sys.executable, "-c", PROBE.format(first=first, fmu=str(FMU))], capture_output=True,
                       text=True, timeout=300, cwd=str(ROOT))
    assert r.returncode == 0, r.stderr[-2000:]
    return r.stdout.split()[-2:]


def test_an_fmu_loaded_first_leaves_its_bundled_pythonfmu_and_importing_it_first_keeps_the_installed_one():
    if not FMU.is_file():
        pytest.skip(f"{FMU} is not built (python build_fmu.py)")
    import pythonfmu
    installed = str(Path(pythonfmu.__file__).resolve())
    path, ok = _probe("")
    print(f"\nFMU first: pythonfmu from {path}, has_binary {ok}")
    assert "resources" in path and Path(path).resolve() != Path(installed) and ok == "False"
    path, ok = _probe("import pythonfmu.builder")
    print(f"installed first: pythonfmu from {path}, has_binary {ok}")
    assert Path(path).resolve() == Path(installed) and ok == "True"
