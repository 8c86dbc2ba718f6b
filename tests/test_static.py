"""Static equilibrium of the mean loads: residual, force balances, and the independent reference state."""
import csv
from pathlib import Path

import numpy as np
import pytest

from hgrbs import GearStage, Parameters
from hgrbs.dofs import DOF, OUTPUT, OUTPUT_NAMES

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
