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


@pytest.fixture
def cosim():
    """libcosim executions, deleted deterministically at teardown (pass or fail): an execution still
    alive at interpreter exit aborts the process about 1 run in 10 (libcosim's teardown of a Python-based
    FMU, "corrupted double-linked list").  ``cosim(obj)`` registers an execution/observer, returns it."""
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


TIERS = {
    "physics": ("test_params", "test_kernel", "test_integrators", "test_static", "test_energy", "test_modes",
                "test_response", "test_drivetrain", "test_jitcache", "test_layout", "test_variant", "test_statistics",
                "test_guards", "test_turbine", "test_turbulence", "test_generator", "test_turbine_sim"),
    "slave": ("test_fmu_slave",),
    "fmu": ("test_fmu_built", "test_ssp", "test_native_host", "test_models", "test_drivetrain_fmu", "test_controller_fmu"),
    "studies": ("test_analysis", "test_sweep", "test_campbell", "test_figures_cli", "test_cli_run", "test_runup"),
}
_TIER_OF = {mod: tier for tier, mods in TIERS.items() for mod in mods}


def pytest_collection_modifyitems(config, items):
    for item in items:
        mod = Path(str(item.fspath)).stem
        tier = _TIER_OF.get(mod)
        if tier is None:
            raise pytest.UsageError(f"{mod}.py is in no test tier: add it to TIERS in tests/conftest.py")
        item.add_marker(getattr(pytest.mark, tier))


# ---- the end of the test process ----------------------------------------------------------------------------
# After the last test has run and been reported, the process ends with os._exit(status), skipping the
# interpreter's teardown.  Why: this process loads dozens of FMUs (every fmpy extraction is a new copy of
# pythonfmu's binary, never unloaded) and libcosim, and the teardown of that mix aborts now and then with
# "corrupted double-linked list" (seen once in ~6 full runs, never in a single test file, never in 240 fmpy
# runs of a script; docs/hosts.md) -- after the results are printed, but with the abort's exit status, which
# would fail a run whose every test passed.  The status pytest computed is the one returned.
_EXIT_STATUS = {}


def pytest_sessionfinish(session, exitstatus):
    _EXIT_STATUS["status"] = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    import os
    import sys
    if "status" not in _EXIT_STATUS or os.environ.get("HGRBS_TEST_NORMAL_EXIT"):
        return                      # not a finished session (e.g. --help), or the teardown asked for
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(_EXIT_STATUS["status"])
