"""Shared fixtures and the test tiers.

Every test module belongs to one tier, given as a pytest marker (``pytest -m physics`` runs one tier):

- ``physics``: the model against analytic or independent numbers (no FMI);
- ``slave``: the pythonfmu slave classes in-process, without building an FMU;
- ``fmu``: built FMUs and SSP packages through real hosts (fmpy, libcosimpy, the project's C host);
- ``studies``: sweeps, figures, the Campbell diagram, the command line.

A module missing from ``TIERS`` is an error at collection: a new test file says which tier it is.

Across the four, two speeds: README's test command runs the fast tier (``-m "not slow"``: every capability on
small cases, <= 5 min warm on the project's 2-core machine); ``SLOW`` lists the long studies (600 s of
turbulence, cold-cache compiles in fresh processes, full sweeps and figure sets), each with why, marked
``slow``: ``.ci/run`` runs them after the fast tier (``pytest -m slow``).
A tier whose host is missing skips with the reason (``pytest.importorskip``/``pytest.skip``), never silently.
"""
from pathlib import Path

import pytest

from hgrbs import GearStage

try:
    # The installed pythonfmu first, before any test loads an FMU in this process: pythonfmu's binary puts the
    # FMU's resources first on sys.path, so a slave's ``import pythonfmu`` in a process that has not imported it
    # yet caches the FMU's bundled copy (no binaries, in a temporary folder) as ``pythonfmu``, and a later
    # ``pythonfmu.builder`` import finds no FMI binary: the session's package build then skipped every FMU test
    # of a module run after tests/test_turbine_cut.py (tests/test_fmu_order.py; docs/hosts.md)
    import pythonfmu.builder  # noqa: F401
except ImportError:            # no pythonfmu: the FMU tiers skip with the reason
    pass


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


@pytest.fixture(scope="session")
def fresh_fmu_cache(tmp_path_factory):
    """One empty stable-cache folder (``HGRBS_FMU_CACHE``) for the session's tests that load FMUs in fresh
    processes without the machine's cache: the first of them compiles the FMUs' physics into it (the one
    cold-cache compile of the session), the others load what it wrote."""
    return tmp_path_factory.mktemp("fmu-cache")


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
            "test_exit", "test_controller_fmu", "test_fmu_order"),
    "studies": ("test_analysis", "test_sweep", "test_campbell", "test_figures_cli", "test_cli_run", "test_runup",
                "test_claims", "test_life_cli", "test_turbine_system", "test_dlc", "test_turbine_cut"),
}
_TIER_OF = {mod: tier for tier, mods in TIERS.items() for mod in mods}

# the slow tier: node ids (a prefix of ``module::test``) -> why each is long.  What each proves on a small case
# is in the fast tier beside it (the note after the colon says where).
SLOW = {
    "test_turbine_system.py::test_600_s_of_turbulence_balance_the_energy_to_1e_3":
        "600 s of class-A turbulence through the five FMUs (the energy balance on 20 s: test_drivetrain.py)",
    "test_turbine_system.py::test_steady_wind_through_the_system_equals_rosco_sim[5.0]": "six winds; 14 m/s is fast",
    "test_turbine_system.py::test_steady_wind_through_the_system_equals_rosco_sim[8.0]": "six winds; 14 m/s is fast",
    "test_turbine_system.py::test_steady_wind_through_the_system_equals_rosco_sim[11.0]": "six winds; 14 m/s is fast",
    "test_turbine_system.py::test_steady_wind_through_the_system_equals_rosco_sim[18.0]": "six winds; 14 m/s is fast",
    "test_turbine_system.py::test_steady_wind_through_the_system_equals_rosco_sim[22.0]": "six winds; 14 m/s is fast",
    "test_fmu_built.py::test_physics_comes_from_a_stable_cache_folder_in_a_fresh_process":
        "a fresh process and an empty FMU cache: the session's one cold compile (fresh_fmu_cache)",
    "test_ssp.py::test_gear_stage_loads_its_physics_from_the_stable_cache_after_the_drivetrain_fmus":
        "fresh processes on the session's cold FMU cache (fresh_fmu_cache)",
    "test_drivetrain_fmu.py::test_drivetrain_fmus_load_after_the_gear_stage_in_one_process":
        "fresh processes on the session's cold FMU cache (fresh_fmu_cache)",
    "test_jitcache.py::test_a_changed_constant_is_compiled_in_without_deleting_a_cache":
        "recompiles a copy of the package once per constant (the hash itself: the fast tests beside it)",
    "test_exit.py::test_fmpy_and_libcosim_in_one_process_exit_normally":
        "20 processes under glibc's malloc checks (the freed-logger crash: the fast test beside it)",
    "test_sweep.py::test_sweep_dataset_coordinates_and_resume":
        "a two-dimensional sweep on a LocalCluster run twice (small sweeps and a failed case: the fast tests)",
    "test_figures_cli.py::test_figures_are_produced":
        "the whole figure set from scratch (each figure kind on small data: the fast tests beside it)",
    "test_dlc.py::test_a_failed_case_is_recorded_and_the_others_go_on":
        "a second DLC set with a failing case, then its rerun (the set and the file: the fast tests beside it)",
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        mod = Path(str(item.fspath)).stem
        tier = _TIER_OF.get(mod)
        if tier is None:
            raise pytest.UsageError(f"{mod}.py is in no test tier: add it to TIERS in tests/conftest.py")
        item.add_marker(getattr(pytest.mark, tier))
        node = item.nodeid.split("/")[-1]
        if any(node == k or node.startswith(k + "[") for k in SLOW):
            item.add_marker(pytest.mark.slow)
