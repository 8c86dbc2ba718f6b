"""Energy balance: with damping, excitation and eccentricity off (and the shafts at rest, so that the balls do
not pass: their passage is a parametric excitation) the total mechanical energy is conserved to the
integrator's accuracy; with damping on it decays."""
import numpy as np

from hgrbs import GearStage, Parameters, SolverSettings
from hgrbs.dofs import N_DOF
from hgrbs.reference import energy_ref


def _conservative():
    ov = {"mesh.c": 0.0, "shaft1.c_t": 0.0, "shaft2.c_t": 0.0, "torque.T_r": 0.0, "mesh.e_r": 0.0,
          "n_in": 0.0, "rho_1": 0.0, "rho_2": 0.0}
    for j in range(1, 5):
        ov.update({f"bearing{j}.c": 0.0, f"bearing{j}.c_sx": 0.0, f"bearing{j}.c_sy": 0.0, f"bearing{j}.c_sz": 0.0})
    return Parameters(ov)


def _run(p, h, t_end=0.02, dt=2e-4):
    m = GearStage(p, SolverSettings(h=h))
    u = m.inputs()
    st = m.static_equilibrium(u)
    y = st.y.copy()
    rng = np.random.default_rng(7)
    y[1:N_DOF] += rng.normal(0.0, 2e-6, N_DOF - 1)       # a few um: every bearing stays in its contacts
    y[N_DOF:2 * N_DOF] += rng.normal(0.0, 2e-3, N_DOF)
    E_static = energy_ref(p, 0.0, st.y, u)
    E = [energy_ref(p, 0.0, y, u)]
    t = 0.0
    while t < t_end - 1e-12:
        y = m.advance(y, t, t + dt, u)
        t += dt
        E.append(energy_ref(p, t, y, u))
    E = np.array(E)
    return (E - E[0]) / (E[0] - E_static)


def test_energy_is_conserved_to_integrator_accuracy():
    p = _conservative()
    # RK4 damps an oscillator by ~(omega h)^6 / 72 of its energy per step: the 4.7 kHz axial modes, which the
    # random perturbation excites, set the drift.  Over a fixed time the drift goes as h^5.
    d1 = np.max(np.abs(_run(p, 2.5e-6)))
    d2 = np.max(np.abs(_run(p, 5e-6)))
    print(f"relative energy drift over 20 ms: h=2.5e-6 {d1:.3e}, h=5e-6 {d2:.3e}, ratio {d2 / d1:.1f}")
    assert d1 < 1e-4
    assert 16.0 < d2 / d1 < 64.0     # the integrator's error (order 5 per unit time), not the model's


def test_energy_decays_with_damping():
    drift = _run(_conservative().replace({"mesh.c": 5.056e4, "shaft1.c_t": 154.9}), 1e-5)
    assert drift[-1] < -0.01
    assert np.all(np.diff(drift) < 1e-9)     # never gains energy
