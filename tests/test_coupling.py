"""The drivetrain variant's ports for a host (docs/coupling.md), on the library (no FMI):

- the terminal angles phi_in, phi_out are the integral of the terminal speeds (against a fine-step recording);
- the interval-mean speeds times H are the angle increments, to rounding;
- a two-mass host coupled through the angles (spring on the angle difference, the gearbox side moving at the mean
  speed) conserves the energy of the coupled system better than one that integrates the sampled speed, and its
  twist does not drift from the angle difference (measured ratios asserted);
- the drivetrain rotor's start check (n_in_tol) names a forgotten n_0.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from hgrbs import GearStageDrivetrain, Parameters, SolverSettings
from hgrbs import turbine as tb
from hgrbs.dofs import DRIVETRAIN_OUTPUT as O, N_OUTPUT_DRIVETRAIN
from hgrbs.statistics import N_STAT

from hgrbs.units import RPM
EPS = np.finfo(float).eps


@pytest.fixture(scope="module")
def stage():
    """The variant as ssp/Drivetrain has it: input.J 73 kg.m2 (the upstream stages), RK4 at 5e-5 s."""
    return GearStageDrivetrain(Parameters({"input.J": 73.0, "torque.T_r": 0.0}), SolverSettings(h=5e-5))


def _steps(m, y, u_of_k, H, n, t0=0.0):
    """n communication steps of H (the FMU's doStep); the outputs at the start and after each step."""
    out, st = np.empty(N_OUTPUT_DRIVETRAIN), np.empty(N_STAT)
    rec = [m.outputs(t0, y, u_of_k(0))]
    for k in range(n):
        t = t0 + k * H
        m.communication_step(y, t, t + H, u_of_k(k), out, st)
        rec.append(out.copy())
    return np.array(rec)


def test_terminal_angles_are_the_integral_of_the_terminal_speeds(stage):
    """A torque surplus with a torque step (the chain accelerates, its torsion rings): phi_in(t) - phi_in(0)
    and phi_out equal the trapezoidal integral of omega_in, omega_out recorded every 1e-5 s to 2e-9 rad
    (the trapezoid's own error on the ringing); the angles of 1 ms communication steps equal the fine
    recording's at the same times to 1e-9 rad (two RK4 grids); the speeds in rad/s are n_in, n_out."""
    m = stage
    u0 = m.inputs(T_load=7000.0)
    u1 = m.inputs(T_in=32000.0, T_load=7000.0)

    def u_of_t(t):
        return u0 if t < 0.01 - 1e-12 else u1

    fine = m.simulate(0.03, 1e-5, u_of_t=u_of_t, n_0=500.0)
    t = fine.t
    for phi, w in (("phi_in", "omega_in"), ("phi_out", "omega_out")):
        integral = np.concatenate([[0.0], np.cumsum(0.5 * np.diff(t) * (fine[w][1:] + fine[w][:-1]))])
        err = np.max(np.abs(fine[phi] - fine[phi][0] - integral))
        print(f"{phi}: |angle - integral of {w}| <= {err:.3g} rad over {fine[phi][-1] - fine[phi][0]:.3g} rad")
        assert err < 2e-9, phi
    np.testing.assert_allclose(fine["omega_in"], fine["n_in"] * RPM, rtol=1e-15)
    np.testing.assert_allclose(fine["omega_out"], fine["n_out"] * RPM, rtol=1e-15)
    y = m.start(500.0, u0)
    coarse = _steps(m, y, lambda k: u0 if k < 10 else u1, 1e-3, 30)
    for phi in ("phi_in", "phi_out"):
        d = np.max(np.abs(coarse[:, O[phi]] - fine[phi][::100]))
        print(f"{phi}: 1 ms steps vs the 1e-5 s recording {d:.3g} rad")
        assert d < 1e-9, phi


def test_mean_speed_times_H_is_the_angle_increment(stage):
    """Over irregular communication steps (1 ms, 0.37 ms, 2 ms, 0), mean speed x H = the increment of the
    angle outputs to 4 ulp, both terminals; at the start and after H = 0 the mean is the point speed; the mean
    differs from the point speed when the speed changes over the step."""
    m = stage
    u = m.inputs(T_load=6000.0)
    y = m.start(500.0, u)
    out, st = np.empty(N_OUTPUT_DRIVETRAIN), np.empty(N_STAT)
    prev = m.outputs(0.0, y, u)
    assert prev[O["omega_in_mean"]] == prev[O["omega_in"]] and prev[O["omega_out_mean"]] == prev[O["omega_out"]]
    t = 0.0
    for H in (1e-3, 3.7e-4, 2e-3, 1e-3, 0.0, 1e-3):
        m.communication_step(y, t, t + H, u, out, st)
        t += H
        for phi, w in (("phi_in", "omega_in_mean"), ("phi_out", "omega_out_mean")):
            d = out[O[phi]] - prev[O[phi]]
            if H > 0:
                assert abs(out[O[w]] * H - d) <= 4 * EPS * abs(d), (H, phi)
            else:
                assert d == 0.0 and out[O[w]] == out[O[w.replace("_mean", "")]]
        if H > 0:
            assert out[O["omega_in_mean"]] != out[O["omega_in"]]
        prev = out.copy()


# ---- a two-mass host ------------------------------------------------------------------------------------
def _two_mass(stage, coupling, n0, T=2.0, H=1e-3, J_h=100.0, f=20.0, dw=1e-3):
    """The stage (free: T_load = 0) driven through an undamped spring k by a host inertia J_h (the pair's
    mode at f), the host started dw fast.  Within a step the host moves exactly (its spring on the twist,
    the gearbox side at the held speed w_s); the stage gets the spring torque at the step's start.
    coupling "speed": the twist integrates w_h - omega_in (the point speed at the step's start);
    "angle": the twist is re-anchored to th_h - phi_in at every step, w_s = omega_in_mean.
    Returns (the energy defect of the coupled system [J] at every point: host kinetic + spring on the true
    angle difference + the stage's port work, less the start; the host twist's drift from the true angle
    difference at the end [rad])."""
    m = stage
    Je = J_h * m.J_tot / (J_h + m.J_tot)
    k = (2 * math.pi * f) ** 2 * Je
    Om = math.sqrt(k / J_h)
    u = m.inputs(T_in=0.0, T_load=0.0)
    y = m.start(n0, u)
    so = m.outputs(0.0, y, u)
    out, st = np.empty(N_OUTPUT_DRIVETRAIN), np.empty(N_STAT)
    wh, th, tw = n0 * RPM * (1 + dw), so[O["phi_in"]], 0.0
    c, s = math.cos(Om * H), math.sin(Om * H)

    def energy(so):
        return 0.5 * J_h * wh * wh + 0.5 * k * (th - so[O["phi_in"]]) ** 2 + so[O["energy.port_work"]]

    n = int(round(T / H))
    E = np.empty(n + 1)
    E[0] = energy(so)
    for i in range(n):
        if coupling == "angle":
            tw, ws = th - so[O["phi_in"]], so[O["omega_in_mean"]]
        else:
            ws = so[O["omega_in"]]
        u[0] = k * tw
        r = wh - ws                                  # the host's exact motion over the step
        tw1 = tw * c + r / Om * s
        wh = ws + r * c - tw * Om * s
        th += ws * H + (tw1 - tw)
        tw = tw1
        m.communication_step(y, i * H, (i + 1) * H, u, out, st)
        so = out.copy()
        E[i + 1] = energy(so)
    return E - E[0], tw - (th - so[O["phi_in"]])


@pytest.mark.parametrize("n0", [500.0, 600.0])
def test_a_two_mass_host_coupled_by_angles_conserves_energy_better(stage, n0):
    """2 s at 1 ms, 500 r/min and 600 r/min (where the mesh frequency, 1 kHz, is the sampling rate: its
    vibration aliases to a constant in the sampled speed).  The secular part of the energy defect (mean over
    the last 0.5 s less the mean over the first 0.5 s) is measured 7.5 J (angles) vs 23.3 J (sampled speed) at
    500 r/min and 1.3 vs 2.7 J at 600 r/min: asserted >= 1.5x smaller with angles.  The host's twist drifts
    from the true angle difference by 6.6e-5 / 7.0e-5 rad with the sampled speed and 1.3e-6 / 4.0e-6 rad (the
    last step's extrapolation, no drift) with angles: asserted >= 10x.  What is left (the largest defect,
    ~25-30 J of ~0.5 MJ of kinetic energy) is the torque held over a step, the same for both."""
    Ea, da = _two_mass(stage, "angle", n0)
    Es, ds = _two_mass(stage, "speed", n0)
    q = len(Ea) // 4
    ta = abs(Ea[-q:].mean() - Ea[:q].mean())
    ts = abs(Es[-q:].mean() - Es[:q].mean())
    print(f"n0 {n0}: secular energy defect angle {ta:.3g} J, speed {ts:.3g} J ({ts / ta:.2f}x); "
          f"max |defect| {np.max(np.abs(Ea)):.3g} / {np.max(np.abs(Es)):.3g} J; twist drift {abs(da):.3g} / "
          f"{abs(ds):.3g} rad ({abs(ds) / abs(da):.0f}x)")
    assert ts >= 1.5 * ta
    assert abs(ds) >= 10 * abs(da)


# ---- the drivetrain rotor ---------------------------------------------------------------------------------
def test_rotor_angle_coupling_twists_by_the_angle_difference():
    """Rotor shaft_coupling 1: after initialize(v, phi0) the twist is the aerodynamic preload; a step re-anchors
    the twist to rotor angle - phi_in / ratio_up and moves the gearbox side at omega_in_mean; the torque read
    with the angle the step started from is the state's (extrapolated) twist, with a new angle the difference."""
    r = tb.Rotor({"shaft_coupling": 1})
    G = r.p["ratio_up"]
    x0 = r.initialize(11.0, 0.25).copy()
    th0 = x0[1]
    assert r.twist(0.25) == pytest.approx(th0, rel=1e-14)
    w = r.n_in0() * RPM
    r.advance(0.0, 1e-3, 11.0, 0.0, 0.25, w)
    # the gearbox side moved by w H / G, the rotor by the integral of its speed
    moved = r.x[4] - x0[4]
    assert r.twist(0.25) == pytest.approx(th0 + moved - w * 1e-3 / G, rel=1e-12)
    assert r.twist(0.25 + w * 1e-3) == pytest.approx(r.x[4] - (0.25 + w * 1e-3) / G, rel=1e-14)
    o = r.outputs(11.0, 0.0, 0.25 + w * 1e-3, w)
    assert o["T_shaft"] == pytest.approx(r.p["k_shaft"] * r.twist(0.25 + w * 1e-3)
                                         + r.p["c_shaft"] * (r.x[0] - w / G), rel=1e-12)


def test_rotor_start_check_names_a_forgotten_n0():
    r = tb.Rotor({"n_rotor0": 24.31})
    assert r.start_speed_mismatch(486.2) is None
    assert r.start_speed_mismatch(486.2 * 1.009) is None
    msg = r.start_speed_mismatch(500.0)
    assert msg is not None and "n_in = 500 rpm" in msg and "486.2 rpm" in msg and "n_0" in msg
    assert "n_in_tol = 0.01" in msg
    assert tb.Rotor({"n_rotor0": 24.31, "n_in_tol": 0.05}).start_speed_mismatch(500.0) is None
