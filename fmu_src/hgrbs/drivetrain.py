"""The wind-turbine drivetrain around the gear stage: wind source, rotor with its upstream stages and pitch
controller, generator with its torque controller.  Plain Python (no FMI): the drivetrain FMU slaves
(``fmu_src/Drivetrain*.py``) wrap these classes one to one, and the tests run them without any FMU.

Signal flow of the closed loop (the Drivetrain system, ``ssp/Drivetrain``)::

    Wind.v -> Rotor.v
    Rotor.n_in  -> GearStage.n_in      (gearbox-side speed of the low-speed shaft times the upstream ratio)
    Rotor.T_in  -> GearStage.T_in      (low-speed shaft torque through the upstream stages, eta_up / ratio_up)
    GearStage.n_out -> Generator.n_gen
    Generator.T_gen -> Rotor.T_gen     (back through ratio_gs * ratio_up to the rotor shaft)

The gear stage (the 22-DOF model) is a vibration model about the nominal rotation ``n_in``: it carries no
rigid-body dynamics of the train (its T_out = T_in / i balances the load terminal, the paper's Eq. 8).  The
rigid-body dynamics of the whole train therefore live in the rotor component, as the standard two-mass model:

    J_rotor  d(omega_r)/dt = T_aero - T_shaft
    J_hs     d(omega_h)/dt = eta_up T_shaft - ratio_up ratio_gs T_gen
    d(theta)/dt            = omega_r - omega_h,      T_shaft = k_shaft theta + c_shaft (omega_r - omega_h)

with ``J_hs`` the gearbox and generator inertias referred to the low-speed shaft.  Aerodynamic torque is
``0.5 rho pi R^3 v^2 Cp(lambda, beta) / lambda`` with the analytic Cp(lambda, beta) of Heier (as used by
Slootweg et al., IEEE Trans. Power Syst. 18 (2003)); a PI pitch controller on omega_h holds the rated speed
above rated wind.  The generator applies ``T = k omega^2`` below rated speed (optimal tip-speed tracking when
``k = k_opt``, :func:`k_optimal`) and ``T = P_rated / omega`` above (constant power), on a low-pass filtered
speed (the gear stage output speed carries mesh-frequency vibration that a 1 ms controller must not alias).

All values are SI (rpm at the speed connectors, as the gear stage's n_in/n_out).  Numbers: a 1.5 MW,
70 m rotor turbine (WindPACT-1.5 MW class: R = 35 m, rotor inertia 3e6 kg.m2); the upstream ratio 20 puts
the gear stage input at ~500 r/min at rated, the paper's speed.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.optimize

from .integrators import ROTOR, rk4_advance
from .layout import pack_rotor
from .params import ParameterError, Rule
from .rotor import CP_C, _cp, rotor_rhs_into  # noqa: F401  (CP_C: public here as before)

RPM = math.pi / 30.0   # rad/s per rpm

def cp(tsr: float, pitch: float) -> float:
    """Power coefficient at tip-speed ratio ``tsr`` and pitch angle ``pitch`` [rad] (>= 0)."""
    return float(_cp(float(tsr), float(pitch)))


# Rotor dynamics compiled with numba (rotor.py: right-hand side on named slots, layout.pack_rotor), stepped
# by the package's one RK4 (integrators.rk4_advance, model id ROTOR) once per 1 ms communication step, where
# Python's per-operation overhead (not arithmetic) would otherwise dominate the drivetrain's speed.


def optimal_tsr() -> tuple[float, float]:
    """(lambda_opt, Cp_max) of the Cp curve at zero pitch."""
    r = scipy.optimize.minimize_scalar(lambda lam: -cp(lam, 0.0), bounds=(2.0, 15.0), method="bounded",
                                       options={"xatol": 1e-9})
    return float(r.x), float(-r.fun)


# ---- parameter tables (name, default, unit, description, rule) ------------------------------------------
@dataclass(frozen=True)
class DTParam:
    name: str
    default: float
    unit: str
    description: str
    rule: Rule = Rule()
    kind: str = "Real"


POS = Rule(0.0, math.inf, lo_open=True)
NONNEG = Rule(0.0)
FRACTION = Rule(0.0, 1.0, lo_open=True)

WIND_PARAMS = (
    DTParam("v_mean", 11.0, "m/s", "Mean wind speed at hub height", Rule(0.0, 50.0)),
    DTParam("TI", 0.10, "1", "Turbulence intensity sigma_u / v_mean (0: no turbulence)", Rule(0.0, 0.5)),
    DTParam("L_u", 340.2, "m", "Longitudinal turbulence integral length scale (IEC 61400-1 Kaimal, 8.1 * 42 m); "
            "the turbulence is a first-order (Ornstein-Uhlenbeck) process with time constant L_u / v_mean", POS),
    DTParam("dt_turb", 0.05, "s", "Sample interval of the turbulence process (linearly interpolated between "
            "samples, so the wind does not depend on the communication step)", Rule(1e-4, 10.0)),
    DTParam("seed", 1, "1", "Seed of the turbulence generator (numpy PCG64)", Rule(0, 2 ** 31 - 1), "Integer"),
    DTParam("gust_V", 0.0, "m/s", "Amplitude of the IEC 61400-1 extreme operating gust (Mexican hat; 0: none)",
            Rule(0.0, 30.0)),
    DTParam("gust_t0", 5.0, "s", "Start time of the gust", NONNEG),
    DTParam("gust_T", 10.5, "s", "Duration of the gust (IEC: 10.5 s)", POS),
)

ROTOR_PARAMS = (
    DTParam("R", 35.0, "m", "Rotor radius (70 m rotor, 1.5 MW class)", POS),
    DTParam("rho_air", 1.225, "kg/m3", "Air density", POS),
    DTParam("J_rotor", 3.0e6, "kg.m2", "Rotor inertia (hub and blades)", POS),
    DTParam("J_hs", 2.4e5, "kg.m2", "Gearbox and generator inertia referred to the low-speed shaft "
            "(generator 30 kg.m2 at ratio 80 plus the gear stages)", POS),
    DTParam("k_shaft", 5.6e7, "N.m/rad", "Torsional stiffness of the low-speed shaft (drivetrain mode ~2.5 Hz)",
            POS),
    DTParam("c_shaft", 3.5e5, "N.m.s/rad", "Torsional damping of the low-speed shaft (damping ratio ~0.05)",
            NONNEG),
    DTParam("ratio_up", 20.0, "1", "Speed ratio of the upstream (planetary) stages, rotor to gear stage input",
            POS),
    DTParam("ratio_gs", 4.0, "1", "Speed ratio of the gear stage z1/z2 (must equal the gear stage's)", POS),
    DTParam("eta_up", 0.97, "1", "Efficiency of the upstream stages (loss proportional to the shaft torque)",
            FRACTION),
    DTParam("n_rotor0", 20.0, "rpm", "Rotor speed at t = 0 (the shaft starts twisted to the aerodynamic "
            "torque at the initial wind)", Rule(0.0, 60.0)),
    DTParam("pitch0", 0.0, "rad", "Pitch angle at t = 0 (the controller's integrator starts holding it)",
            Rule(0.0, 1.6)),
    DTParam("n_rated", 25.0, "rpm", "Rated rotor speed: the pitch controller's set point", POS),
    DTParam("Kp", 1.2, "s", "Proportional gain of the pitch controller [rad per rad/s]", NONNEG),
    DTParam("Ki", 0.5, "1", "Integral gain of the pitch controller [rad per rad]", NONNEG),
    DTParam("pitch_max", 0.5236, "rad", "Largest pitch angle (30 deg)", Rule(0.0, 1.6)),
    DTParam("pitch_rate", 0.1396, "rad/s", "Largest pitch rate (8 deg/s)", POS),
    DTParam("pitch_tau", 0.2, "s", "Time constant of the pitch actuator", POS),
    DTParam("h", 5e-3, "s", "Internal RK4 step (sub-steps of each communication step)", Rule(1e-5, 0.1)),
)



def check_params(table, values: dict | None, component: str) -> dict:
    """Defaults overridden by ``values``, each validated (ParameterError names the component variable)."""
    out = {p.name: p.default for p in table}
    known = {p.name: p for p in table}
    for k, v in (values or {}).items():
        if k not in known:
            raise ParameterError(f"{component}.{k}", v, "one of " + ", ".join(known), reason="not a parameter")
        out[k] = v
    for k, p in known.items():
        try:
            v = float(out[k])
        except (TypeError, ValueError):
            raise ParameterError(f"{component}.{k}", out[k], p.rule.describe(), reason="not a number") from None
        if p.kind == "Integer":
            if not math.isfinite(v) or v != int(v):
                raise ParameterError(f"{component}.{k}", out[k], "an integer", reason="not an integer")
            v = int(v)
        if not p.rule.ok(v):
            raise ParameterError(f"{component}.{k}", v, p.rule.describe())
        out[k] = v
    return out


def k_optimal(rotor: dict | None = None) -> float:
    """Generator torque constant [N.m.s2/rad2] that holds the rotor at lambda_opt below rated."""
    r = check_params(ROTOR_PARAMS, rotor, "Rotor")
    lam, cpm = optimal_tsr()
    G = r["ratio_up"] * r["ratio_gs"]
    return r["eta_up"] * 0.5 * r["rho_air"] * math.pi * r["R"] ** 5 * cpm / (lam ** 3 * G ** 3)


GENERATOR_PARAMS = (
    DTParam("k_opt", round(k_optimal(), 6), "N.m.s2/rad2", "Torque constant of the k*omega^2 law below rated "
            "speed (default: k_optimal() of the default rotor, optimal tip-speed ratio tracking)", POS),
    DTParam("P_rated", 1.5e6, "W", "Rated power: constant-power torque P_rated/omega above rated speed", POS),
    DTParam("tau_filt", 0.05, "s", "Time constant of the generator speed low-pass filter", POS),
    DTParam("n_gen0", 1600.0, "rpm", "Initial state of the speed filter (set it to the generator speed the "
            "run starts at: ratio_up * ratio_gs * n_rotor0)", NONNEG),
)


# ---- wind ---------------------------------------------------------------------------------------------
class Wind:
    """Hub-height wind speed: mean + seeded turbulence (exact discretisation of an Ornstein-Uhlenbeck
    process of std TI*v_mean and time constant L_u/v_mean, sampled every dt_turb and linearly interpolated)
    + the IEC 61400-1 extreme operating gust.  ``speed(t)`` is a pure function of t for given parameters."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(WIND_PARAMS, params, "Wind")
        self._rng = np.random.Generator(np.random.PCG64(p["seed"]))
        self._samples = [0.0]
        vm = p["v_mean"]
        self._sigma = p["TI"] * vm
        self._a = math.exp(-p["dt_turb"] * vm / p["L_u"]) if vm > 0 else 0.0

    def _extend(self, k: int):
        s, a, sig = self._samples, self._a, self._sigma
        while len(s) <= k:
            # exact OU update keeps the stationary std sigma at any dt_turb
            s.append(a * s[-1] + sig * math.sqrt(1.0 - a * a) * float(self._rng.standard_normal()))

    def turbulence(self, t: float) -> float:
        if self._sigma == 0.0:
            return 0.0
        x = max(t, 0.0) / self.p["dt_turb"]
        k = int(x)
        self._extend(k + 1)
        w = x - k
        return (1.0 - w) * self._samples[k] + w * self._samples[k + 1]

    def gust(self, t: float) -> float:
        p = self.p
        tau = t - p["gust_t0"]
        if p["gust_V"] == 0.0 or tau < 0.0 or tau > p["gust_T"]:
            return 0.0
        T = p["gust_T"]
        return -0.37 * p["gust_V"] * math.sin(3 * math.pi * tau / T) * (1.0 - math.cos(2 * math.pi * tau / T))

    def speed(self, t: float) -> float:
        return max(0.0, self.p["v_mean"] + self.turbulence(t) + self.gust(t))


# ---- rotor, upstream stages and pitch ------------------------------------------------------------------
class Rotor:
    """Two-mass rotor / low-speed shaft / upstream stages with the pitch controller.

    State ``x = [omega_r, omega_h, theta, pitch, integral of the speed error]``.  Inputs held over a
    communication step: wind speed ``v`` [m/s], generator torque ``T_gen`` [N.m]."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(ROTOR_PARAMS, params, "Rotor")
        self.G = p["ratio_up"] * p["ratio_gs"]
        self.w_rated = p["n_rated"] * RPM
        self.area_r3 = 0.5 * p["rho_air"] * math.pi * p["R"] ** 3
        self.P = pack_rotor(p)
        self.x = np.zeros(5)

    def aero_torque(self, omega_r: float, v: float, pitch: float) -> tuple[float, float, float]:
        """(T_aero [N.m], tsr, Cp) at rotor speed omega_r [rad/s], wind v [m/s]."""
        if v <= 0.0:
            return 0.0, 0.0, 0.0
        lam = omega_r * self.p["R"] / v
        c = cp(lam, pitch)
        return self.area_r3 * v * v * c / max(lam, 1e-3), lam, c

    def initialize(self, v: float) -> np.ndarray:
        """Start at n_rotor0 and pitch0, with the shaft twisted to carry the aerodynamic torque at wind v
        and the pitch controller's integrator preloaded so that it holds pitch0 at zero speed error."""
        p = self.p
        w0 = p["n_rotor0"] * RPM
        b0 = min(p["pitch0"], p["pitch_max"])
        T_a, _, _ = self.aero_torque(w0, v, b0)
        self.x = np.array([w0, w0, T_a / p["k_shaft"], b0, b0 / p["Ki"] if p["Ki"] > 0 else 0.0])
        return self.x

    def rhs(self, x, v: float, T_gen: float) -> np.ndarray:
        """Time derivative of the state ``x`` at wind ``v`` and generator torque ``T_gen``."""
        dx = np.empty(5)
        rotor_rhs_into(0.0, np.asarray(x, dtype=float), self.P, np.array([float(v), float(T_gen)]), dx)
        return dx

    def advance(self, t: float, dt: float, v: float, T_gen: float) -> np.ndarray:
        """RK4 over [t, t + dt] in equal sub-steps no longer than ``h``; inputs held."""
        n = max(1, int(math.ceil(dt / self.p["h"] - 1e-9)))       # equal sub-steps, none longer than h
        x, _, ok = rk4_advance(ROTOR, self.x, 0.0, float(dt), float(dt) / n, self.P,
                               np.array([float(v), float(T_gen)]))
        if not ok:
            raise FloatingPointError(f"rotor state stopped being finite at t = {t + dt:.6g} s")
        self.x = x
        return x

    OUTPUTS = ("n_in", "T_in", "n_rotor", "T_aero", "T_shaft", "P_aero", "P_loss", "tsr", "Cp", "pitch")
    OUTPUT_UNITS = {"n_in": "rpm", "T_in": "N.m", "n_rotor": "rpm", "T_aero": "N.m", "T_shaft": "N.m",
                    "P_aero": "W", "P_loss": "W", "tsr": "1", "Cp": "1", "pitch": "rad"}

    def outputs(self, v: float) -> dict[str, float]:
        p = self.p
        wr, wh, th, beta, _ = self.x
        T_a, lam, c = self.aero_torque(wr, v, beta)
        T_s = p["k_shaft"] * th + p["c_shaft"] * (wr - wh)
        return {
            "n_in": wh * p["ratio_up"] / RPM,
            "T_in": p["eta_up"] * T_s / p["ratio_up"],
            "n_rotor": wr / RPM,
            "T_aero": T_a,
            "T_shaft": T_s,
            "P_aero": T_a * wr,
            "P_loss": (1.0 - p["eta_up"]) * T_s * wh,
            "tsr": lam,
            "Cp": c,
            "pitch": beta,
        }


# ---- generator and its torque controller ---------------------------------------------------------------
class Generator:
    """Torque controller on the low-pass filtered generator speed: k omega^2 below rated speed
    omega_rated = (P_rated / k)^(1/3), P_rated / omega above (the two meet there, so T is continuous)."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(GENERATOR_PARAMS, params, "Generator")
        self.k = p["k_opt"]
        self.w_rated = (p["P_rated"] / self.k) ** (1.0 / 3.0)
        self.w_f = p["n_gen0"] * RPM

    def torque(self, w: float) -> float:
        w = max(w, 0.0)
        return self.k * w * w if w <= self.w_rated else self.p["P_rated"] / w

    def advance(self, dt: float, n_gen: float):
        """Exact first-order filter update for the speed held over dt."""
        a = math.exp(-dt / self.p["tau_filt"])
        self.w_f = a * self.w_f + (1.0 - a) * n_gen * RPM

    OUTPUTS = ("T_gen", "P_gen", "n_filt")
    OUTPUT_UNITS = {"T_gen": "N.m", "P_gen": "W", "n_filt": "rpm"}

    def outputs(self, n_gen: float) -> dict[str, float]:
        T = self.torque(self.w_f)
        return {"T_gen": T, "P_gen": T * n_gen * RPM, "n_filt": self.w_f / RPM}


def simulate_plain(t_end: float, dt: float = 1e-3, wind: dict | None = None, rotor: dict | None = None,
                   generator: dict | None = None, ratio_gs: float | None = None) -> dict[str, np.ndarray]:
    """Run wind + rotor + generator without the gear stage (rigid gear stage: n_out = ratio_gs * n_in),
    with the same Jacobi exchange as the co-simulation.  Returns arrays keyed by output name."""
    W, Rt = Wind(wind), Rotor(rotor)
    Gn = Generator({"k_opt": k_optimal(rotor), "n_gen0": Rt.p["n_rotor0"] * Rt.G, **(generator or {})})
    i_gs = Rt.p["ratio_gs"] if ratio_gs is None else ratio_gs
    v = W.speed(0.0)
    Rt.initialize(v)
    ro = Rt.outputs(v)
    go = Gn.outputs(ro["n_in"] * i_gs)
    n = int(round(t_end / dt))
    rec = {k: np.empty(n + 1) for k in ("t", "v", *Rotor.OUTPUTS, *Generator.OUTPUTS)}

    def store(k, t):
        rec["t"][k], rec["v"][k] = t, v
        for name, val in (*ro.items(), *go.items()):
            rec[name][k] = val

    store(0, 0.0)
    for k in range(n):
        t = k * dt
        n_gen = ro["n_in"] * i_gs
        Rt.advance(t, dt, v, go["T_gen"])
        Gn.advance(dt, n_gen)
        v = W.speed(t + dt)
        ro = Rt.outputs(v)
        go = Gn.outputs(ro["n_in"] * i_gs)
        store(k + 1, t + dt)
    return rec
