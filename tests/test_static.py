"""Static equilibrium of the mean loads: residual, force balances, and the independent reference state."""
import csv
from pathlib import Path

import numpy as np
import pytest

from hgrbs import GearStage, Parameters
from hgrbs.dofs import DOF, DOF_NAMES as DOF_NAMES_, OUTPUT, OUTPUT_NAMES

# the independent implementation's numbers (a copy of ../shared/spec/reference_static.csv, committed so that a
# clone without ../shared runs the comparison; test_reference_copy_is_the_shared_one checks the copy)
REF = Path(__file__).resolve().parent / "data" / "reference_static.csv"
SHARED_REF = Path(__file__).resolve().parents[1].parent / "shared" / "spec" / "reference_static.csv"


def test_residual_below_1e6_newton(ref_static):
    print("static residual", ref_static.residual, "N; iterations", ref_static.iterations)
    assert ref_static.residual < 1e-6
    assert ref_static.y[DOF["input.theta"]] == 0.0      # pinned
    assert np.all(ref_static.y[22:] == 0.0)             # at rest, phase 0


def test_mesh_force_carries_the_input_torque(ref_model, ref_static):
    out = ref_model.static_outputs(ref_static)
    p = ref_model.params
    assert out[OUTPUT["mesh.F"]] == pytest.approx(p["T_in"] / p.base_radius(1), rel=1e-9)
    assert out[OUTPUT["T_out"]] == pytest.approx(p["T_in"] / p.ratio, rel=1e-12)


def test_bearing_loads_balance_weights_mesh_force_and_thrust(ref_model, ref_static):
    """Each shaft with its bearing masses is a free body: the loads carried to the housing (Eq. 20) balance
    gravity and the mesh force (x, y) and the helical thrust (z)."""
    out = ref_model.static_outputs(ref_static)
    p = ref_model.params
    P = ref_model.P_static
    from hgrbs.layout import P_CPSI, P_SPSI, P_TB
    F = out[OUTPUT["mesh.F"]]
    g = p["g"]
    for shaft, sign, bearings in ((1, -1.0, (1, 2)), (2, +1.0, (3, 4))):
        W = (p[f"gear{shaft}.m"] + sum(p[f"bearing{j}.m"] for j in bearings)) * g
        Fb = {c: sum(out[OUTPUT[f"bearing{j}.F_{c}"]] for j in bearings) for c in "xyz"}
        assert Fb["x"] == pytest.approx(sign * F * P[P_CPSI], rel=1e-9)
        assert Fb["y"] == pytest.approx(-W + sign * F * P[P_SPSI], rel=1e-9)
        assert Fb["z"] == pytest.approx(sign * F * P[P_TB], rel=1e-9)
        # the thrust is carried by the bearing that faces it (opposed pair)
        assert min(abs(out[OUTPUT[f"bearing{j}.F_z"]]) for j in bearings) > 0.0


REF_SHA256 = "6f442287060f4946b4d284d801ca70672dbb4f1e8fc7b0f88b0bddcb819fa736"


def test_reference_copy_is_the_shared_one():
    """The committed copy is the file the spec ships (its hash recorded here); where ../shared is beside
    the clone, the spec's file must still be that one (a changed spec means re-copying it)."""
    import hashlib
    assert hashlib.sha256(REF.read_bytes()).hexdigest() == REF_SHA256
    if SHARED_REF.exists():
        assert hashlib.sha256(SHARED_REF.read_bytes()).hexdigest() == REF_SHA256, "shared spec changed: re-copy it"


def test_agrees_with_independent_implementation(ref_model, ref_static):
    """reference_static.csv comes from an independent implementation of MODEL.md: within 1 %."""
    ref = {r["quantity"]: float(r["value"]) for r in csv.DictReader(REF.open())}
    out = ref_model.static_outputs(ref_static)
    for name in OUTPUT_NAMES:
        if name in ref and name != "n_out":
            assert out[OUTPUT[name]] == pytest.approx(ref[name], rel=1e-2, abs=1e-9), name
    modes = ref_model.linearize(ref_static).frequencies
    for k in range(1, 23):
        assert modes[k - 1] == pytest.approx(ref[f"mode{k}"], rel=1e-2, abs=1e-3), f"mode{k}"
    f = ref_model.params.frequencies()
    for j in range(1, 5):
        assert f[f"bearing{j}.f_ballpass"] == pytest.approx(ref[f"bearing{j}.f_ballpass"], rel=1e-3)


def test_static_state_of_other_loads_and_switches():
    """Half torque, 700 r/min, the printed clearance reading and tan(beta): still an equilibrium."""
    for ov in ({"T_in": 14000.0}, {"n_in": 700.0, "clearance_model": 1}, {"mesh.base_helix": 0},
               {"bearing1.gamma_0": 0.0, "bearing2.gamma_0": 0.0}):
        m = GearStage(Parameters(ov))
        st = m.static_equilibrium()
        assert st.residual < 1e-6, ov


def test_compiled_static_energy_is_the_reference_potential_with_minus_the_forces_as_gradient(ref_model, ref_static):
    """kernel.static_energy (what the compiled minimisation descends) equals the numpy reference's energy at
    rest, and its central differences are minus the generalised forces (so its minimum is the equilibrium)."""
    from hgrbs import kernel
    from hgrbs.reference import energy_ref
    P, u = ref_model.P_static, ref_static.u
    rng = np.random.default_rng(3)
    for _ in range(10):
        y = ref_static.y.copy()
        y[:22] *= 1.0 + 0.2 * rng.standard_normal(22)
        E = kernel.static_energy(0.0, y, P, u)
        assert E == pytest.approx(energy_ref(ref_model.params_static, 0.0, y, u), rel=1e-12)
    y = ref_static.y.copy()
    y[:22] *= 1.05                                     # away from the equilibrium: forces of all sizes
    f = kernel.generalized_forces(0.0, y, P, u)
    for k in range(22):
        d = 1e-8 if DOF_NAMES_[k].endswith("theta") else 1e-10
        yp, ym = y.copy(), y.copy()
        yp[k] += d
        ym[k] -= d
        dE = (kernel.static_energy(0.0, yp, P, u) - kernel.static_energy(0.0, ym, P, u)) / (2 * d)
        assert dE == pytest.approx(-f[k], rel=2e-5, abs=1e-3 * np.max(np.abs(f))), DOF_NAMES_[k]


@pytest.mark.parametrize("over,inputs", [({}, {}), ({}, {"T_in": 0.0}),
                                         ({"bearing1.gamma_0": 5e-5, "bearing2.gamma_0": 5e-5}, {}),
                                         ({"mesh.k": 5e10}, {"T_in": 2e4})])
def test_compiled_minimisation_finds_the_state_of_the_scipy_trust_region(monkeypatch, over, inputs):
    """The compiled damped-Newton minimisation (statics.py) and scipy's trust region on the reference energy
    (the fallback) give the same equilibrium."""
    from hgrbs import statics
    m = GearStage(Parameters(over))
    u = m.inputs(**inputs)
    fast = m.static_equilibrium(u)
    monkeypatch.setattr(statics, "minimise_static_energy", lambda x0, *a: (x0, 0, False))   # force the fallback
    slow = m.static_equilibrium(u)
    assert fast.residual < 1e-7 and slow.residual < 1e-7
    np.testing.assert_allclose(fast.y, slow.y, rtol=0, atol=1e-9 * np.max(np.abs(slow.y)))
