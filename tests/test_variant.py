"""The drivetrain variant (MODEL.md "The drivetrain variant"): the same right-hand side as the base with the
chain free, torque ports at both ends, a frame that follows the input terminal, and energy states."""
import math

import numpy as np
import pytest

from hgrbs import GearStageDrivetrain, Parameters, SolverSettings
from hgrbs.dofs import (BEARING_LOAD_NAMES, DOF, DOF_NAMES, DRIVETRAIN_OUTPUT, DRIVETRAIN_OUTPUT_NAMES,
                        DRIVETRAIN_OUTPUTS, E_BALL, E_DISS, E_PORT, N_DOF, N_STATE_DRIVETRAIN, OMEGA, OUTPUT,
                        PHI, RS_TW, RS_W, RS_WAERO, TH1, TH2, TH_D, TH_L)
from hgrbs.reference import forces_ref, rhs_drivetrain_ref

from hgrbs.units import RPM
TORSION = ("input.theta", "gear1.theta", "gear2.theta", "load.theta")   # frame-dependent outputs


@pytest.fixture(scope="module")
def dt():
    return GearStageDrivetrain()


def _random_states(y0, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        y = y0.copy()
        y[:N_DOF] += rng.normal(0.0, 3e-5, N_DOF)
        y[N_DOF:2 * N_DOF] += rng.normal(0.0, 2e-2, N_DOF)
        y[PHI] = rng.uniform(0.0, 200.0)
        y[OMEGA] = rng.uniform(0.0, 120.0)
        y[E_PORT:E_BALL + 1] = rng.normal(0.0, 1e3, 3)
        y[RS_W] = rng.uniform(0.5, 3.0)
        y[RS_TW] = rng.normal(1e-3, 5e-4)
        y[RS_WAERO:] = rng.normal(0.0, 1e3, 2)
        yield y, rng.uniform(0.0, 3.0)


@pytest.mark.parametrize("overrides", [
    {},
    {"clearance_model": 1, "mesh.base_helix": 0},
    {"rho_1": 1e-4, "rho_2": 3e-5, "mesh.e_r": 3e-6, "bearing2.gamma_0": 0.0, "bearing3.N_b": 5,
     "mesh.alpha_1": 0.3},
    {"rotor.inside": 1, "lss.c": 2e6, "upstream.eta": 0.95, "mesh.e_r": 3e-6},
])
def test_kernel_equals_numpy_reference(dt, overrides):
    """The compiled variant = its numpy twin (reference.py), with the rotor side inside too (rotor.inside 1:
    T_in from the low-speed shaft, the rotor's speed and the shaft's twist as states)."""
    rs = {k: v for k, v in overrides.items() if k in ("rotor.inside", "lss.c", "upstream.eta")}
    p = Parameters({k: v for k, v in overrides.items() if k not in rs})
    m = GearStageDrivetrain(p, rotor_side=rs)
    u = m.inputs(T_load=6000.0, T_aero=6.5e5)
    y0 = dt.start(500.0, dt.inputs())
    for y, t in _random_states(y0, 5, seed=len(overrides)):
        a = m.rhs(t, y, u)
        b = rhs_drivetrain_ref(p, t, y, u, m.rotor_side)
        assert a.shape == b.shape == (N_STATE_DRIVETRAIN,)
        scale = np.abs(b) + 1e-10 * np.max(np.abs(b[N_DOF:2 * N_DOF]))
        out = m.outputs(t, y, u)
        if rs:
            assert np.all(a[RS_W:] != 0.0) and a[RS_W] == pytest.approx(b[RS_W], rel=1e-12)
        else:
            assert np.all(a[RS_W:] == 0.0)         # the rotor side is inert when it is not inside
        f, Fb, F, delta, T1 = forces_ref(p, t, y, _ref_inputs(m, y, u), variant=True)
        # the ball-pass power is a sum of cancelling terms (each bearing's y F_bx - x F_by at its cage speed):
        # its error is relative to their size
        w = m.absolute_speeds(y)
        scale[E_BALL] = abs(b[E_BALL]) + sum(
            (abs(y[DOF[f"bearing{j}.y"]] * Fb[j - 1, 0]) + abs(y[DOF[f"bearing{j}.x"]] * Fb[j - 1, 1]))
            * abs(w[1 if j <= 2 else 2]) for j in range(1, 5))
        assert np.max(np.abs(a - b) / scale) < 1e-10
        ix = DRIVETRAIN_OUTPUT
        np.testing.assert_allclose(out[ix["bearing1.F_x"]:ix["bearing1.F_x"] + 12], Fb.ravel(), rtol=1e-10, atol=1e-9)
        v = y[N_DOF:2 * N_DOF]
        want = {"mesh.F": F, "mesh.delta": delta,
                "shaft1.T": p["shaft1.k_t"] * (y[TH_D] - y[TH1]) + p["shaft1.c_t"] * (v[TH_D] - v[TH1]),
                "shaft2.T": p["shaft2.k_t"] * (y[TH2] - y[TH_L]) + p["shaft2.c_t"] * (v[TH2] - v[TH_L]),
                "mesh.DTE": p.base_radius(1) * y[TH1] - p.base_radius(2) * y[TH2],
                "n_in": (y[OMEGA] + v[TH_D]) / RPM, "n_out": (p.ratio * y[OMEGA] + v[TH_L]) / RPM,
                "energy.port_work": y[E_PORT], "energy.dissipated": y[E_DISS],
                "energy.ball_pass_work": y[E_BALL]}
        for name, w in want.items():
            assert out[ix[name]] == pytest.approx(w, rel=1e-10, abs=1e-300), name
        np.testing.assert_array_equal(out[:N_DOF], y[:N_DOF])
        if rs:
            from hgrbs.reference import rotor_side_torque_ref
            Ts, _ = rotor_side_torque_ref(m.rotor_side, p, y)
            assert out[ix["lss.T"]] == pytest.approx(Ts, rel=1e-12)
            assert out[ix["n_rotor"]] == pytest.approx(y[RS_W] / RPM, rel=1e-15)
            assert out[ix["energy.rotor_side"]] == pytest.approx(
                0.5 * m.rotor_side["rotor.J"] * y[RS_W] ** 2 + 0.5 * m.rotor_side["lss.k"] * y[RS_TW] ** 2, rel=1e-12)
            return                          # with the shaft inside, T_in is not an input: the checks below are the port's
        # no direct feedthrough from the torques: the outputs read the state (and the eccentricities, which
        # enter the mesh deflection through the centroids: mesh.F and mesh.delta alone)
        np.testing.assert_array_equal(out, m.outputs(t, y, m.inputs(T_in=1.0, T_load=-3.0, rho_1=u[2], rho_2=u[3])))
        other = m.outputs(t, y, m.inputs(T_load=6000.0, rho_1=u[2] + 1e-5, rho_2=u[3] + 1e-5))
        assert sorted(np.nonzero(other != out)[0]) == sorted([ix["mesh.F"], ix["mesh.delta"]])


def _ref_inputs(m, y, u):
    """u with T_in the rotor side's shaft torque through the upstream stages when it is inside."""
    if not m.inside:
        return u
    from hgrbs.reference import rotor_side_torque_ref
    Ts, _ = rotor_side_torque_ref(m.rotor_side, m.params, y)
    u = np.array(u, dtype=float)
    u[0] = m.rotor_side["upstream.eta"] * Ts / m.rotor_side["upstream.ratio"]
    return u


def test_output_table():
    assert "T_out" not in DRIVETRAIN_OUTPUT_NAMES
    for n in ("n_in", "n_out", "shaft1.T", "shaft2.T", "mesh.DTE", "energy.port_work", "energy.dissipated",
              "energy.ball_pass_work", *DOF_NAMES, *BEARING_LOAD_NAMES, "mesh.F", "mesh.delta"):
        assert n in DRIVETRAIN_OUTPUT_NAMES
    assert len(set(DRIVETRAIN_OUTPUT_NAMES)) == len(DRIVETRAIN_OUTPUTS)
    assert {r.name: r.unit for r in DRIVETRAIN_OUTPUTS}["energy.port_work"] == "J"


def test_balanced_torques_hold_the_speed_and_the_static_loads(dt):
    """T_in = i T_load at 500 r/min: mean speed, shaft torque, mesh force and bearing loads stay at the start's."""
    p = dt.params
    u = dt.inputs()
    assert u[1] == pytest.approx(7161.97, abs=0.01)
    w = dt.simulate(1.0, 1e-3, u=u, n_0=500.0).window(0.5)
    T_in = u[0]
    assert np.mean(w["n_in"]) == pytest.approx(500.0, rel=1e-3)
    assert np.mean(w["n_out"]) == pytest.approx(500.0 * p.ratio, rel=1e-3)
    assert np.mean(w["shaft1.T"]) == pytest.approx(T_in, rel=5e-3)
    assert np.mean(w["shaft2.T"]) == pytest.approx(T_in / p.ratio, rel=5e-3)
    assert np.mean(w["mesh.F"]) == pytest.approx(T_in / p.base_radius(1), rel=5e-3)
    st = dt.static_equilibrium(T_in, 500.0)
    so = dt.base.static_outputs(st)
    for j in range(1, 5):
        names = [f"bearing{j}.F_{c}" for c in "xyz"]
        mean_res = np.mean(np.sqrt(sum(w[n] ** 2 for n in names)))
        static_res = math.sqrt(sum(so[OUTPUT[n]] ** 2 for n in names))
        assert mean_res == pytest.approx(static_res, rel=1e-2), j


def test_torque_surplus_accelerates_the_chain_at_dT_over_J_tot(dt):
    p = dt.params
    dT = 5000.0
    u = dt.inputs(T_load=(p["T_in"] - dT) / p.ratio)
    r = dt.simulate(0.45, 1e-4, u=u, n_0=500.0)
    J_tot = p["input.J"] + p["gear1.J"] + p.ratio ** 2 * (p["gear2.J"] + p["load.J"])
    assert dt.J_tot == pytest.approx(J_tot)
    f1 = dt.linearize(500.0).frequencies[1]          # lowest elastic mode (train torsion, ~87 Hz)
    period = 1.0 / f1
    t_a = 0.1
    t_b = t_a + int(0.3 / period) * period            # whole periods of the lowest mode
    k = (r.t >= t_a) & (r.t <= t_b)
    for name, ratio in (("n_in", 1.0), ("n_out", p.ratio)):
        slope = np.polyfit(r.t[k], r[name][k] * RPM / ratio, 1)[0]
        assert slope == pytest.approx(dT / J_tot, rel=2e-2), name
    assert r["n_in"][-1] > 500.0 + 0.8 * dT / J_tot * 0.45 / RPM


@pytest.mark.parametrize("n_b", [None, 5])
def test_energy_balance(n_b):
    """port work + ball-pass work = change of (kinetic + elastic + gravity) energy + dissipated, with
    rho = e_r = 0: the balls orbiting at fixed displacements change the bearings' potential by the ball-pass
    work (W_ball = int sum dV/dphi_k phi_k' dt), which acts on no DOF; so W_port = dE + D - W_ball."""
    over = {"mesh.e_r": 0.0, "rho_1": 0.0, "rho_2": 0.0}
    if n_b:
        over.update({"bearing1.N_b": n_b, "bearing3.N_b": n_b})    # few balls: a strong ball-pass ripple
    m = GearStageDrivetrain(Parameters(over))
    p = m.params
    u = m.inputs(T_load=(p["T_in"] - 5000.0) / p.ratio)
    y0 = m.start(500.0, u)
    r = m.simulate(0.3, 1e-3, u=u, n_0=500.0)
    y1 = r.y_final
    E0, E1 = m.energy(0.0, y0, u), m.energy(0.3, y1, u)
    w0, w1 = m.absolute_speeds(y0), m.absolute_speeds(y1)
    J = np.array([p["input.J"], p["gear1.J"], p["gear2.J"], p["load.J"]])
    dKE = 0.5 * J @ (w1 ** 2 - w0 ** 2)
    assert dKE > 5e4
    W_port, D, W_ball = y1[E_PORT], y1[E_DISS], y1[E_BALL]
    assert r["energy.port_work"][-1] == W_port and D > 0.0
    residual = W_port + W_ball - (E1 - E0) - D
    assert abs(residual) < 1e-5 * dKE, (residual, W_ball, D, dKE)
    if n_b:   # the sign of the ball-pass work is resolved: the wrong one would miss by 2 |W_ball|
        assert abs(residual) < 1e-2 * abs(W_ball), (residual, W_ball)


def test_a_torque_step_keeps_the_speeds_continuous():
    """A step of T_in at a communication point: the speeds are a state (continuous); across it they move only
    by what the new acceleration gives over one solver step.  (A fixed step of 2e-5 s: the comparison of two
    runs that end tau apart needs the integration error well below the acceleration's share over tau.)"""
    dt = GearStageDrivetrain(solver=SolverSettings(h=2e-5, ramp=0.0))     # rhs() has no clean-start ramp
    u0 = dt.inputs()
    u1 = u0.copy()
    u1[0] += 10_000.0
    y = dt.start(500.0, u0)
    t = 0.0
    for _ in range(20):
        y = dt.advance(y, t, t + 1e-3, u0)
        t += 1e-3
    y_minus = dt.integrate(y, t, t + 1e-3, u0)         # the end of the interval before the step, not rebased
    t += 1e-3
    y_plus = dt.rebase(y_minus)                         # what the next interval starts from
    speeds = ("n_in", "n_out")
    o_minus = dt.outputs(t, y_minus, u0)
    o_plus = dt.outputs(t, y_plus, u1)
    for n in speeds:
        assert o_plus[DRIVETRAIN_OUTPUT[n]] == pytest.approx(o_minus[DRIVETRAIN_OUTPUT[n]], rel=1e-12)
    np.testing.assert_allclose(dt.absolute_speeds(y_plus), dt.absolute_speeds(y_minus), rtol=1e-12)
    # over a tiny interval on either side the speeds move by that side's acceleration only, and the input
    # terminal's acceleration jumps by the torque step over J_d at once
    tau = 1e-7
    acc_minus = dt.rhs(t, y_plus, u0)
    acc_plus = dt.rhs(t, y_plus, u1)
    tors = [N_DOF + i for i in (TH_D, TH1, TH2, TH_L)]
    assert acc_plus[tors[0]] - acc_minus[tors[0]] == pytest.approx(10_000.0 / dt.params["input.J"], rel=1e-9)
    w_plus = dt.absolute_speeds(y_plus)
    after = dt.absolute_speeds(dt.integrate(y_plus, t, t + tau, u1)) - w_plus
    before = w_plus - dt.absolute_speeds(dt.integrate(y, t - 1e-3, t - tau, u0))
    for change, acc in ((after, acc_plus), (before, acc_minus)):
        a = acc[tors]
        assert np.all(np.abs(change - a * tau) <= 1e-3 * np.abs(a) * tau + 1e-9 * np.abs(w_plus)), (change, a * tau)
    rel = np.abs(after - acc_plus[tors] * tau) / np.abs(w_plus)
    assert np.max(rel) < 1e-9


def _history(t):
    u = np.array([28647.89, 7161.97, 5e-5, 5e-5, 0.0])
    if t >= 0.01 - 1e-12:
        u[0] += 5000.0
    if t >= 0.03 - 1e-12:
        u[1] -= 1000.0
    return u


def test_response_does_not_depend_on_how_the_frame_follows(dt):
    """The same torque history with communication steps H = 1e-3 and 1e-4 s (rebased at each), and with no
    rebase at all: the frame-independent outputs agree to 1e-6 of their peak-to-peak; the absolute angles
    at the end too."""
    T = 0.06
    a = dt.simulate(T, 1e-3, u_of_t=_history, n_0=500.0)
    b = dt.simulate(T, 1e-4, u_of_t=_history, n_0=500.0)
    c = dt.simulate(T, 1e-3, u_of_t=_history, n_0=500.0, frame_every=math.inf)
    assert a.y_final[OMEGA] != c.y_final[OMEGA]      # the frames did differ
    # the interval means are means over each output interval (1e-3 vs 1e-4 s): not the same quantity
    names = [n for n in DRIVETRAIN_OUTPUT_NAMES if n not in TORSION and not n.endswith("_mean")]
    for other, step in ((b, 10), (c, 1)):
        for n in names:
            x, z = a[n], other[n][::step]
            assert len(x) == len(z)
            ptp = max(np.ptp(x), 1e-300)
            assert np.max(np.abs(x - z)) <= 1e-6 * ptp + 1e-12 * np.max(np.abs(x)), n
        r = dt.ratio
        for name, ratio in zip(TORSION, (1.0, 1.0, r, r)):
            i = DOF[name]
            phi_a = ratio * a.y_final[PHI] + a.y_final[i]
            phi_o = ratio * other.y_final[PHI] + other.y_final[i]
            assert phi_a == pytest.approx(phi_o, rel=1e-11), name


def test_linearised_modes_are_the_base_models(dt):
    """Free at both ends in both models: one zero frequency, the elastic ones equal.  What remains is the
    driven shaft's ball positions: the variant's balls follow gear 2's absolute angle, the base's the nominal
    one, so at the start they sit c (theta_2 - i theta_1) apart (~ -2 mrad), where the base's own frequencies
    change by up to 0.1 % per mrad of ball angle (the parametric stiffness of ball passage)."""
    mv = dt.linearize(500.0)
    mb = dt.base.linearize(dt.static_equilibrium(dt.inputs()[0], 500.0))
    assert mv.frequencies[0] < 1e-3 and mb.frequencies[0] < 1e-3
    assert mv.frequencies[1] > 10.0      # an elastic mode (the train torsion: ~43 Hz with input.J = 73 kg.m2)
    np.testing.assert_allclose(mv.frequencies[1:], mb.frequencies[1:], rtol=2e-3)
    # the two mass matrices are the same (rho = 0): no inertia moved or added
    np.testing.assert_allclose(mv.M, mb.M, rtol=1e-14)


@pytest.mark.parametrize("k", [1, 2, 3, 4, 17])
def test_free_vibration_rings_at_the_linearised_frequencies(k):
    """Start from the static state with the velocity of one mode (chain at rest, balanced torques, no
    excitation): a damped sinusoid fitted to its modal coordinate rings at the linearised damped frequency to
    0.5 % (modes: train torsion ~87 Hz, axial ~104 Hz, lateral ~132 and ~196 Hz, the mesh mode ~2.34 kHz)."""
    import scipy.optimize
    m = GearStageDrivetrain(Parameters({"mesh.e_r": 0.0, "rho_1": 0.0, "rho_2": 0.0}))
    u = m.inputs()
    modes = m.linearize(0.0)
    fd, zeta = modes.damped()
    y0 = m.start(0.0, u)
    shape = modes.shapes[:, k]
    y0[N_DOF:2 * N_DOF] += 2e-6 * 2 * math.pi * modes.frequencies[k] / np.max(np.abs(shape)) * shape
    r = m.simulate(0.08, 2e-5, u=u, n_0=0.0, y0=y0)
    q = np.column_stack([r[n] for n in DOF_NAMES]) - y0[:N_DOF]
    x = q @ modes.M @ shape                     # the modal coordinate
    s = np.signbit(x - np.mean(x))
    idx = np.nonzero(s[1:] != s[:-1])[0]
    f0 = (len(idx) - 1) / (2 * (r.t[idx[-1]] - r.t[idx[0]]))      # first guess from the zero crossings

    def ring(t, A, sigma, f, ph, c):
        return A * np.exp(-sigma * t) * np.cos(2 * np.pi * f * t + ph) + c

    popt, _ = scipy.optimize.curve_fit(ring, r.t, x, p0=[np.max(np.abs(x)), 2 * np.pi * f0 * 0.02, f0, -np.pi / 2, 0.0])
    f = popt[2]
    assert f == pytest.approx(fd[k], rel=5e-3), (k, f, fd[k], zeta[k])
    if zeta[k] < 0.05:
        assert f == pytest.approx(modes.frequencies[k], rel=5e-3), (k, f, modes.frequencies[k])


def test_rotor_side_energy_balance_and_rest():
    """rotor.inside = 1: started at rest relative to the stage (the shaft twisted to carry T_in), the chain
    holds its speed under the balancing torques; after a 10 % step of T_aero the whole chain's balance holds:
    W_aero - W_load + W_ball = change of (stage + rotor + shaft energy) + E_diss + rotor-side loss, with
    rho = e_r = 0 (where the stage's own balance holds, test above)."""
    from hgrbs.dofs import DRIVETRAIN_OUTPUT as ix
    p = Parameters({"rho_1": 0.0, "rho_2": 0.0, "mesh.e_r": 0.0})
    m = GearStageDrivetrain(p, SolverSettings(h=5e-5), rotor_side={"rotor.inside": 1})
    u = m.inputs()
    y = m.start(500.0, u)
    assert u[4] == pytest.approx(u[0] * 24.4347 / 0.98)
    e0 = m.energy(0.0, y, u) + m.outputs(0.0, y, u)[ix["energy.rotor_side"]]
    y1 = m.advance(y, 0.0, 0.2, u)
    o = m.outputs(0.2, y1, u)
    assert o[ix["n_rotor"]] == pytest.approx(500.0 / 24.4347, rel=2e-5)    # at rest: the speed held
    assert o[ix["lss.T"]] == pytest.approx(u[0] * 24.4347 / 0.98, rel=1e-3)
    u2 = u.copy()
    u2[4] *= 1.1
    y2 = m.advance(y1, 0.2, 0.7, u2)
    o2 = m.outputs(0.7, y2, u2)
    W_load = u[1] * (o2[ix["phi_out"]] - (y[PHI] * p.ratio + y[TH_L]))
    lhs = o2[ix["energy.aero_work"]] - W_load + o2[ix["energy.ball_pass_work"]]
    rhs = (m.energy(0.7, y2, u2) + o2[ix["energy.rotor_side"]] - e0 + o2[ix["energy.dissipated"]]
           + o2[ix["energy.rotor_side_loss"]])
    assert o2[ix["n_rotor"]] > o[ix["n_rotor"]]                  # the step accelerates the rotor
    assert abs(lhs - rhs) < 1e-6 * abs(o2[ix["energy.aero_work"]]), (lhs, rhs)
