"""Shared fixtures and the test tiers.

Every test module belongs to one tier, given as a pytest marker (``pytest -m physics`` runs one tier):

- ``physics``: the model against analytic or independent numbers (no FMI);
- ``slave``: the pythonfmu slave classes in-process, without building an FMU;
- ``fmu``: built FMUs and SSP packages through real hosts (fmpy, libcosimpy, the project's C host);
- ``studies``: sweeps, figures, the Campbell diagram, the command line.

A module missing from ``TIERS`` is an error at collection: a new test file says which tier it is.
A tier whose host is missing skips with the reason (``pytest.importorskip``/``pytest.skip``), never silently.
"""
from pathlib import Path

import pytest

from hgrbs import GearStage, Parameters


@pytest.fixture(scope="session")
def ref_model():
    return GearStage()


@pytest.fixture(scope="session")
def ref_static(ref_model):
    return ref_model.static_equilibrium()


@pytest.fixture(scope="session")
def built_packages(tmp_path_factory):
    """``build_fmu.py --no-warm`` into one folder for the session: every FMU and SSP package of this tree,
    built once for the modules that run them (each module's ``built`` fixture returns it)."""
    import importlib.util
    pytest.importorskip("pythonfmu", reason="pythonfmu is not installed: the FMUs cannot be built")
    from pythonfmu.builder import FmuBuilder
    if not FmuBuilder.has_binary():
        pytest.skip("pythonfmu has no FMI binary for this platform")
    root = Path(__file__).resolve().parents[1]
    spec = importlib.util.spec_from_file_location("_hgrbs_build_fmu_for_tests", root / "build_fmu.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    d = tmp_path_factory.mktemp("packages")
    assert mod.main(["--build-dir", str(d), "--no-warm"]) == 0
    return d


@pytest.fixture
def cosim():
    """libcosim executions, deleted deterministically at teardown (pass or fail), so that each test's FMU
    instances are freed by the test that made them.  (The abort at exit once blamed on executions left
    alive was pythonfmu's binary, fixed in the C loader: docs/hosts.md, tests/test_exit.py.)
    ``cosim(obj)`` registers an execution/observer, returns it."""
    pytest.importorskip("libcosimpy", reason="libcosimpy (OSP libcosim) is not installed: second host missing")
    import gc
    alive = []
    yield lambda obj: alive.append(obj) or obj
    # destroyed here even when a failed test's traceback still holds the objects (pytest keeps it for the
    # report): the C object is released now and the pointer cleared, so the later __del__ is a no-op.
    # Executions (with their FMU instances) first, then observers.
    alive.sort(key=lambda o: type(o).__name__ != "CosimExecution")
    for obj in alive:
        attr = f"_{type(obj).__name__}__ptr"            # libcosimpy's private pointer (name-mangled)
        if getattr(obj, attr, None) is not None:
            obj.__del__()
            setattr(obj, attr, None)
    alive.clear()
    gc.collect()


@pytest.fixture(autouse=True)
def _fmpy_logger_proxy():
    """After every test, fmpy's logger proxy points at the project's permanent dispatcher again: a test's own
    ``simulate_fmu(..., logger=...)`` leaves it at a callback that is freed after the call, and the next
    message of an FMU on fmpy's default callbacks would call freed memory (hgrbs_tools.hosts.fmpy_host)."""
    yield
    import sys
    if "fmpy" in sys.modules:
        from hgrbs_tools.hosts.fmpy_host import rearm_logger_proxy
        rearm_logger_proxy()


TIERS = {
    "physics": ("test_params", "test_kernel", "test_integrators", "test_static", "test_energy", "test_modes",
                "test_response", "test_drivetrain", "test_jitcache", "test_layout", "test_variant", "test_statistics",
                "test_guards", "test_coupling", "test_life", "test_life_online", "test_turbine", "test_turbulence",
                "test_generator", "test_turbine_sim"),
    "slave": ("test_fmu_slave", "test_coupling_slave", "test_life_slave"),
    "fmu": ("test_fmu_built", "test_ssp", "test_native_host", "test_models", "test_drivetrain_fmu",
            "test_exit", "test_controller_fmu"),
    "studies": ("test_analysis", "test_sweep", "test_campbell", "test_figures_cli", "test_cli_run", "test_runup",
                "test_claims", "test_life_cli", "test_turbine_system", "test_dlc"),
}
_TIER_OF = {mod: tier for tier, mods in TIERS.items() for mod in mods}


def pytest_collection_modifyitems(config, items):
    for item in items:
        mod = Path(str(item.fspath)).stem
        tier = _TIER_OF.get(mod)
        if tier is None:
            raise pytest.UsageError(f"{mod}.py is in no test tier: add it to TIERS in tests/conftest.py")
        item.add_marker(getattr(pytest.mark, tier))
