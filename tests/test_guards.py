"""Guarded integration: the RK4 stability limit and the refusal of a step above it, the divergence guard's
bounds, DP5's collapse/rejection limits, the automatic step (stable and converged, also for a stiffer
mesh), the clean start."""
import math

import numpy as np
import pytest

from hgrbs import GearStage, IntegrationError, ParameterError, Parameters, SolverSettings
from hgrbs.dofs import BEARING_LOAD_NAMES, N_DOF, OUTPUT
from hgrbs.integrators import GEAR_STAGE, dp5_run
from hgrbs.model import AUTO_MARGIN, H_GRID, STABILITY_MARGIN
from hgrbs.statistics import (MAX_CONTACT_DEFLECTION, MAX_DISPLACEMENT, N_STAT, STAT, STEP_COLLAPSED,
                              TOO_MANY_STEPS)


def test_stability_limit_of_the_reference_system(ref_model, ref_static):
    hs = ref_model.stability_limit(ref_static)
    assert hs == pytest.approx(9.4e-5, rel=0.02)          # MODEL.md: fastest mode 4.7 kHz
    assert ref_model.check_step(ref_static) == hs          # solver.h = 0 (automatic) passes


@pytest.mark.parametrize("h", [5e-4, 1.5e-4])
def test_a_step_above_the_stability_limit_is_refused(ref_static, h):
    m = GearStage(solver=SolverSettings(h=h))
    with pytest.raises(ParameterError) as ei:
        m.check_step(ref_static)
    msg = str(ei.value)
    assert "solver.h" in msg and repr(h) in msg and "8.4" in msg and "stability limit" in msg, msg
    assert ei.value.name == "solver.h" and ei.value.value == h


def test_the_limit_moves_with_the_parameters():
    soft = GearStage(solver=SolverSettings(h=8e-5))
    stiff = GearStage(Parameters({"mesh.k": 5e10}), SolverSettings(h=8e-5))
    assert soft.check_step() > 8e-5 / STABILITY_MARGIN
    with pytest.raises(ParameterError, match=r"solver\.h"):
        stiff.check_step()                                  # 8e-5 s is fine for the reference mesh only


def test_dp5_first_step_is_not_checked(ref_static):
    m = GearStage(solver=SolverSettings(method="DP5", h=5e-4))
    m.check_step(ref_static)


def _pp(m, T=1.0):
    w = m.simulate(T, 1e-4).window(0.5)
    return {k: np.ptp(w[k]) for k in ("mesh.F",) + BEARING_LOAD_NAMES}


@pytest.mark.parametrize("n_in", [500.0, 3000.0])
def test_the_automatic_step_meets_the_1_percent_criterion(n_in):
    """Mesh force and bearing-load p-p (after 0.5 s) within 1 % of a run at a quarter of the step."""
    p = Parameters({"n_in": n_in})
    auto = GearStage(p)
    h = auto.step_size()
    assert h == {500.0: 5e-5, 3000.0: 2e-5}[n_in]
    assert (H_GRID / h) == pytest.approx(round(H_GRID / h), abs=1e-9)     # divides 1e-4 s
    a, b = _pp(auto), _pp(GearStage(p, SolverSettings(h=h / 4)))
    dev = max(abs(a[k] - b[k]) / b[k] for k in a)
    print(f"{n_in} r/min: h = {h:g} s, largest p-p deviation {dev:.2e}")
    assert dev <= 0.01


def test_a_stiffer_mesh_runs_stably_and_converged_with_the_automatic_step():
    p = Parameters({"mesh.k": 5e10})
    m = GearStage(p)
    st = m.static_equilibrium()
    hs = m.check_step(st)
    h = m.step_size()
    assert hs < 0.8 * 9.4e-5 and h <= AUTO_MARGIN * hs
    a, b = _pp(m), _pp(GearStage(p, SolverSettings(h=h / 4)))
    dev = max(abs(a[k] - b[k]) / b[k] for k in a)
    print(f"mesh.k = 5e10: h_stab {hs:.3g} s, automatic step {h:.3g} s, p-p deviation {dev:.2e}")
    assert dev <= 0.01
    # the old default step of the reference mesh now lies beyond this mesh's limit? (it does not: 2e-5 s)
    assert 2e-5 < STABILITY_MARGIN * hs


def test_a_forced_divergence_stops_within_the_bounds(ref_model, ref_static):
    """solver.h = 5e-4 s without the initialization check (the test hook: advance is called directly):
    IntegrationError naming the bound, the variable and the time; nothing recorded lies beyond the bounds
    and the caller's state is untouched."""
    m = GearStage(solver=SolverSettings(h=5e-4))
    u = m.inputs()
    y = ref_static.y.copy()
    y_before = y.copy()
    s = m.new_statistics()
    rec = []
    with pytest.raises(IntegrationError) as ei:
        for k in range(1000):
            y = m.advance(y, k * 1e-3, (k + 1) * 1e-3, u, stats=s)
            rec.append((y.copy(), s.copy()))
    msg = str(ei.value)
    assert ("MAX_DISPLACEMENT" in msg or "MAX_CONTACT_DEFLECTION" in msg) and "t = " in msg, msg
    assert ei.value.variable is not None and ei.value.variable in msg
    assert np.array_equal(ref_static.y, y_before)
    for yk, sk in rec:
        assert np.all(np.isfinite(yk)) and np.all(np.isfinite(sk))
        assert np.max(np.abs(np.delete(yk[:N_DOF], [0, 7, 17, 21]))) <= MAX_DISPLACEMENT
        for j in range(4):
            kc = m.params[f"bearing{j + 1}.K_c"]
            assert sk[STAT[f"bearing{j + 1}.Q_max"]] <= kc * MAX_CONTACT_DEFLECTION ** 1.5
    # the stats array passed to the failing advance was not touched either
    if rec:
        np.testing.assert_array_equal(s, rec[-1][1])


def test_non_finite_state_names_the_variable(ref_model, ref_static):
    y = ref_static.y.copy()
    y[N_DOF + 4] = math.nan
    with pytest.raises(IntegrationError, match=r"= nan stopped being finite at t = "):
        ref_model.advance(y, 0.0, 1e-4)


def test_dp5_collapse_and_rejections_end_with_an_error_not_a_hang(ref_model, ref_static):
    u = ref_model.inputs()
    s = np.empty(N_STAT)
    tr = np.empty((0, 1))
    # a tolerance no step can meet: rejections in a row, then an error
    y, h, nacc, nrej, st, tf, i, v, _ = dp5_run(GEAR_STAGE, ref_static.y, 0.0, 1e-3, 1e-5, 1e-14, 1e-300, 1e-3,
                                                ref_model.P, u, s, False, 0.0, 0.0, tr)
    assert st in (STEP_COLLAPSED, TOO_MANY_STEPS) and nrej > 0
    m = GearStage(solver=SolverSettings(method="DP5", rtol=1e-14, atol=1e-300))
    with pytest.raises(IntegrationError, match="DP5"):
        m.advance(ref_static.y, 0.0, 1e-3, u)


def test_dp5_automatic_first_step(ref_model, ref_static):
    u = ref_model.inputs()
    m = GearStage(solver=SolverSettings(method="DP5", h=0.0))
    assert m.h_next == 0.0
    y = m.advance(ref_static.y, 0.0, 1e-3, u)
    assert 0.0 < m.h_next <= m.solver.hmax
    ref = GearStage(solver=SolverSettings(h=2e-6)).advance(ref_static.y, 0.0, 1e-3, u)
    assert np.max(np.abs(y[:N_DOF] - ref[:N_DOF])) < 1e-8


def test_the_clean_start_removes_the_ring_down():
    """With solver.ramp = 0.3 s the 87 Hz torsion mode starts without its ring-down: the torsional p-p of
    the first 0.2 s stays far below that of a start without the ramp; after the ramp the excitations are all on."""
    T = 0.3
    ramped = GearStage(solver=SolverSettings(ramp=T)).simulate(0.6, 1e-4)
    plain = GearStage(solver=SolverSettings(ramp=0.0)).simulate(0.6, 1e-4)
    tw = OUTPUT["gear1.theta"]
    first = slice(0, 2000)
    assert np.ptp(ramped.data[first, tw]) < 0.5 * np.ptp(plain.data[first, tw])
    F = ramped["mesh.F"]
    assert F[0] == pytest.approx(ramped["mesh.F"][1], rel=1e-4)        # no ripple at the start
    late = slice(-1000, None)
    assert np.ptp(F[late]) == pytest.approx(np.ptp(plain["mesh.F"][late]), rel=0.2)


# ---- a static overload is refused at the start, naming the load ------------------------------------------
def test_a_static_overload_is_refused_naming_the_load():
    """20x the reference torque: the static state is beyond MAX_DISPLACEMENT (what the first step reported
    as a diverging integration); check_step refuses it as T_in, with the bound and the ratio to the
    reference.  The reference load passes."""
    from hgrbs import GearStageDrivetrain
    T_ref = Parameters()["T_in"]
    m = GearStage()
    st = m.static_equilibrium(m.inputs(T_in=20 * T_ref))
    assert np.max(np.abs(np.delete(st.y[:N_DOF], [0, 7, 17, 21]))) > MAX_DISPLACEMENT     # it is beyond
    with pytest.raises(ParameterError) as ei:
        m.check_step(st)
    msg = str(ei.value)
    print("\n" + msg)
    assert ei.value.name == "T_in" and ei.value.value == pytest.approx(20 * T_ref)
    assert "static overload" in msg and "MAX_DISPLACEMENT" in msg and "20x the reference" in msg, msg
    dt = GearStageDrivetrain()
    with pytest.raises(ParameterError, match="T_in"):
        dt.check_step(dt.inputs(T_in=20 * T_ref))
    m.check_step(m.static_equilibrium())                      # the reference passes


def test_a_divergence_names_the_likely_causes_in_order():
    """The message of a diverging step names what to look at, most likely first: for the drivetrain
    variant the host's coupling and input.J before the step and the inputs; for the stage alone the step."""
    from hgrbs import GearStageDrivetrain
    from hgrbs.model import CAUSES, GEAR_STAGE_DRIVETRAIN
    dt = GearStageDrivetrain(solver=SolverSettings(h=5e-4, ramp=0.0))      # unstable, no initialization check
    u = dt.inputs()
    y = dt.start(None, u)
    with pytest.raises(IntegrationError) as ei:
        for k in range(1000):
            y = dt.advance(y, k * 1e-3, (k + 1) * 1e-3, u)
    msg = str(ei.value)
    assert CAUSES[GEAR_STAGE_DRIVETRAIN] in msg
    order = [msg.index(w) for w in ("coupling", "input.J", "solver.h", "T_load")]
    assert order == sorted(order), msg
    m = GearStage(solver=SolverSettings(h=5e-4, ramp=0.0))
    y = m.static_equilibrium().y.copy()
    with pytest.raises(IntegrationError) as ei:
        for k in range(1000):
            y = m.advance(y, k * 1e-3, (k + 1) * 1e-3)
    assert CAUSES[GEAR_STAGE] in str(ei.value) and "coupling" not in str(ei.value)
