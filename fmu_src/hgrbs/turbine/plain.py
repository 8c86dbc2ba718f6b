"""The turbine without FMI: wind, rotor, the gear stage as one rigid body and the generator, closed by the same
Jacobi exchange as the co-simulation of ssp/Drivetrain (the stand-in the library's studies and tests use)."""
from __future__ import annotations

import numpy as np

from ..params import Parameters
from ..units import RPM
from .generator import Generator
from .rotor import Rotor, k_optimal
from .wind import Wind


class RigidStage:
    """The gear stage as one rigid body (no FMI, no 22-DOF model): the stand-in of :func:`simulate_plain`.
    ``J_tot domega_in/dt = T_in - i T_load`` with J_tot = input.J + gear1.J + i^2 (gear2.J + load.J) of the
    stage's parameters (``input_J``: the drivetrain variant's default, the upstream stages referred to the
    stage input), i = z1/z2; exact update for the torques held over a step."""

    def __init__(self, stage: Parameters | dict | None = None, n_0: float | None = None,
                 input_J: float | None = None):
        from ..variant import N_0, parameters          # the variant's defaults (variant_parameters.csv)
        p = parameters(stage)
        n_0 = N_0 if n_0 is None else float(n_0)
        self.i = p.ratio
        jd = p["input.J"] if input_J is None else float(input_J)
        self.J = jd + p["gear1.J"] + self.i ** 2 * (p["gear2.J"] + p["load.J"])
        self.w = n_0 * RPM
        self.phi = 0.0                  # the input terminal's angle [rad]
        self.w_mean = self.w            # its mean speed over the last step [rad/s]

    def advance(self, dt: float, T_in: float, T_load: float):
        a = (T_in - self.i * T_load) / self.J
        self.w_mean = self.w + 0.5 * dt * a if dt > 0 else self.w
        self.phi += dt * self.w_mean
        self.w += dt * a

    def outputs(self) -> dict[str, float]:
        return {"n_in": self.w / RPM, "n_out": self.i * self.w / RPM, "phi_in": self.phi,
                "omega_in_mean": self.w_mean}

    def kinetic_energy(self) -> float:
        return 0.5 * self.J * self.w ** 2


def simulate_plain(t_end: float, dt: float = 1e-3, wind: dict | None = None, rotor: dict | None = None,
                   generator: dict | None = None, stage: Parameters | dict | None = None,
                   input_J: float | None = None) -> dict[str, np.ndarray]:
    """Run wind + rotor + the rigid stage (:class:`RigidStage` of ``stage``) + generator, with the same
    Jacobi exchange as the co-simulation of ssp/Drivetrain.  Returns arrays keyed by output name (the
    rigid stage's n_in, n_out among them)."""
    W, Rt = Wind(wind), Rotor(rotor, stage)
    Gn = Generator({"k_opt": k_optimal(rotor, stage), "n_gen0": Rt.p["n_rotor0"] * Rt.G, **(generator or {})})
    St = RigidStage(stage, Rt.n_in0(), input_J)
    v = W.speed(0.0)
    Rt.initialize(v, St.phi)
    so = St.outputs()
    ro = Rt.outputs(v, so["n_in"], so["phi_in"], so["omega_in_mean"])
    go = Gn.outputs(so["n_out"])
    n = int(round(t_end / dt))
    rec = {k: np.empty(n + 1) for k in ("t", "v", *Rotor.OUTPUTS, *Generator.OUTPUTS, "n_in", "n_out", "phi_in",
                                     "omega_in_mean", "E_stage")}

    def store(k, t):
        rec["t"][k], rec["v"][k] = t, v
        for name, val in (*ro.items(), *go.items(), *so.items()):
            rec[name][k] = val
        rec["E_stage"][k] = St.kinetic_energy()

    store(0, 0.0)
    for k in range(n):
        t = k * dt
        Rt.advance(t, dt, v, so["n_in"], so["phi_in"], so["omega_in_mean"])
        Gn.advance(dt, so["n_out"])
        St.advance(dt, ro["T_in"], go["T_gen"])
        v = W.speed(t + dt)
        so = St.outputs()
        ro = Rt.outputs(v, so["n_in"], so["phi_in"], so["omega_in_mean"])
        go = Gn.outputs(so["n_out"])
        store(k + 1, t + dt)
    return rec
