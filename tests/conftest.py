import pytest

from hgrbs import GearStage, Parameters


@pytest.fixture(scope="session")
def ref_model():
    return GearStage()


@pytest.fixture(scope="session")
def ref_static(ref_model):
    return ref_model.static_equilibrium()
