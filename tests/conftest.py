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
