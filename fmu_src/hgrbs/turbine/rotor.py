"""The turbine's rotor: its inertia, the compliant low-speed shaft, the upstream stages and the pitch loop, stepped
by the package's one RK4 on the compiled right-hand side of rotor_model.py.  Plain Python (no FMI): the
turbine FMU slaves (``fmu_src/models/Drivetrain*/``) wrap these classes one to one, and the tests run them
without any FMU.

The loop is closed THROUGH the gear stage (the Drivetrain system, ``ssp/Drivetrain``, with the stage's
drivetrain variant ``HelicalGearStageDrivetrain``: torques in at both terminals, speeds out)::

    Wind.v -> Rotor.v
    Rotor.T_in  -> GearStage.T_in      (low-speed shaft torque through the upstream stages, eta_up / ratio_up)
    GearStage.n_in -> Rotor.n_in       (the stage input's speed; / ratio_up: the gearbox side of the shaft)
    GearStage.n_out -> Generator.n_gen
    Generator.T_gen -> GearStage.T_load

The cut is at the compliant low-speed shaft: the rotor holds the rotor inertia and the shaft, the stage
everything that turns on the gearbox side (its ``input.J`` the upstream stages referred to its input,
``load.J`` the generator rotor), so the rotor holds no gearbox-side inertia of its own (the old ``J_hs``,
which counted the stage and the generator a second time, is gone: nothing of it is left outside the stage)::

    J_rotor d(omega_r)/dt = T_aero - T_shaft,    d(theta)/dt = omega_r - omega_g,    omega_g = n_in / ratio_up
    T_shaft = k_shaft theta + c_shaft (omega_r - omega_g),     T_in = eta_up T_shaft / ratio_up

``ratio_gs`` is the gear stage's own z1/z2 (``hgrbs.Parameters().ratio``): the stage's parameters own it, and
:func:`k_optimal` takes it from a ``stage`` argument (a ``Parameters``; default: the reference gear stage).
Aerodynamic torque is ``0.5 rho pi R^3 v^2 Cp(lambda, beta) / lambda`` with the analytic Cp(lambda, beta) of
Heier (as used by Slootweg et al., IEEE Trans. Power Syst. 18 (2003)); a PI pitch controller on the rotor speed
holds the rated speed above rated wind.  The generator applies ``T = k omega^2`` below rated speed (optimal
tip-speed tracking when ``k = k_opt``, :func:`k_optimal`) and ``T = P_rated / omega`` above (constant power),
on a low-pass filtered speed (the gear stage output speed carries mesh-frequency vibration that a 1 ms
controller must not alias); it integrates no inertia (the stage's ``load.J`` is the generator rotor).

:class:`RigidStage` is the stage as one rigid body (its inertias referred to its input, the ratio z1/z2), the
stand-in of :func:`simulate_plain` (no FMI, no 22-DOF model).

All values are SI (rpm at the speed connectors, as the gear stage's n_in/n_out).  The tables' defaults
(turbine/parameters.csv) are a generic 1.5 MW, 70 m rotor turbine (R = 35 m, rotor inertia 3e6 kg.m2,
upstream ratio 20: the gear stage input at ~500 r/min at rated, the paper's speed) that the library's own
studies use; the reference turbine of ``ssp/Drivetrain`` (the WindPACT rotor, shaft and ROSCO) is
``ssp/Drivetrain/turbine.yaml``'s, set by hgrbs_tools.systems.ssp.
"""
from __future__ import annotations

import functools
import math

import numpy as np

from ..integrators import ROTOR, rk4_advance
from ..params import Parameters
from ..units import RPM
from .parameters import ROTOR_PARAMS, check_params, stage_ratio
from .rotor_model import N_ROTOR_STATE, X_ANGLE, _cp, pack_rotor, read_table, rotor_cp, rotor_rhs_into


def cp(tsr: float, pitch: float) -> float:
    """Power coefficient at tip-speed ratio ``tsr`` and pitch angle ``pitch`` [rad] (>= 0)."""
    return float(_cp(float(tsr), float(pitch)))


# Rotor dynamics compiled with numba (rotor.py: right-hand side on named slots, layout.pack_rotor), stepped
# by the package's one RK4 (integrators.rk4_advance, model id ROTOR) once per 1 ms communication step, where
# Python's per-operation overhead (not arithmetic) would otherwise dominate the drivetrain's speed.


@functools.lru_cache(maxsize=None)
def optimal_tsr() -> tuple[float, float]:
    """(lambda_opt, Cp_max) of the Cp curve at zero pitch (computed on first call, then cached: the curve
    is fixed, and importing this module runs no optimisation)."""
    import scipy.optimize
    r = scipy.optimize.minimize_scalar(lambda lam: -cp(lam, 0.0), bounds=(2.0, 15.0), method="bounded",
                                       options={"xatol": 1e-9})
    return float(r.x), float(-r.fun)


def k_optimal(rotor: dict | None = None, stage: Parameters | dict | None = None) -> float:
    """Generator torque constant [N.m.s2/rad2] that holds the rotor at lambda_opt below rated, for the
    rotor parameters ``rotor`` and the gear stage ``stage`` (its ratio z1/z2; default the reference)."""
    r = check_params(ROTOR_PARAMS, rotor, "Rotor")
    lam, cpm = optimal_tsr()
    G = r["ratio_up"] * stage_ratio(stage)
    return r["eta_up"] * 0.5 * r["rho_air"] * math.pi * r["R"] ** 5 * cpm / (lam ** 3 * G ** 3)


# ---- rotor, low-speed shaft, upstream stages and pitch ---------------------------------------------------
SPEED_COUPLING, ANGLE_COUPLING, IN_STAGE = 0, 1, 2   # Rotor's shaft_coupling (docs/coupling.md; 2: docs/ssp.md)


class Rotor:
    """Rotor inertia, compliant low-speed shaft and upstream stages, with the pitch controller; the gearbox
    side of the shaft is the gear stage's input terminal (its speed an input, the shaft torque an output).

    State ``x = [omega_r, theta, pitch, integral of the speed error, rotor angle]``.  Inputs held over a
    communication step: wind speed ``v`` [m/s] and the gear stage's input terminal, by ``shaft_coupling``:

    - 0 (speed): its speed ``n_in`` [rpm]: the twist theta integrates omega_r - n_in / ratio_up (the speed
      sampled at the step's start, held), the damper takes the same speed;
    - 1 (angle): its angle ``phi_in`` [rad] and interval-mean speed ``omega_in_mean`` [rad/s]
      (HelicalGearStageDrivetrain's ports): at each step's start the twist is the angle difference
      theta = rotor angle - phi_in / ratio_up, within the step the gearbox side moves on at the mean speed, the
      damper takes it.  The twist never drifts from the angle difference of the two models' states, so the
      work the shaft hands over is the work the stage receives (docs/coupling.md)."""

    def __init__(self, params: dict | None = None, stage: Parameters | dict | None = None):
        self.p = p = check_params(ROTOR_PARAMS, params, "Rotor")
        self.G = p["ratio_up"] * stage_ratio(stage)
        self.w_rated = p["n_rated"] * RPM
        self.area_r3 = 0.5 * p["rho_air"] * math.pi * p["R"] ** 3
        self.P = pack_rotor(p)
        self.coupling = int(p["shaft_coupling"])
        self.x = np.zeros(N_ROTOR_STATE)
        self._stepped_phi = math.nan        # the phi_in the last step started from (angle coupling)
        self.table_range = None             # (tsr lo, hi, pitch lo, hi) of the rotor table (cp_model 1)
        if p["cp_model"] == 1:
            pitch, tsr, _ = read_table()
            self.table_range = (float(tsr[0]), float(tsr[-1]), float(pitch[0]), float(pitch[-1]))
        self.t_off_table = 0.0              # time spent off the table [s] (judged at each step's start)
        self._table_warning = None          # the first excursion's message, until the slave takes it

    def aero_torque(self, omega_r: float, v: float, pitch: float) -> tuple[float, float, float]:
        """(T_aero [N.m], tsr, Cp) at rotor speed omega_r [rad/s], wind v [m/s]."""
        if v <= 0.0:
            return 0.0, 0.0, 0.0
        lam = omega_r * self.p["R"] / v
        c = float(rotor_cp(float(lam), float(pitch), self.P))
        return self.area_r3 * v * v * c / max(lam, 1e-3), lam, c

    def n_in0(self) -> float:
        """The gear stage's input speed at the start [rpm]: the rotor's n_rotor0 through the upstream ratio
        (the stage's n_0)."""
        return self.p["n_rotor0"] * self.p["ratio_up"]

    def start_speed_mismatch(self, n_in: float) -> str | None:
        """The check of the start (n_in_tol): None when the gear stage's input speed n_in [rpm] at the first
        step is within n_in_tol of n_rotor0 * ratio_up, else the warning to log.  A stage started at another
        speed (its n_0 forgotten) meets the rotor with a shaft twisting at the speed difference: the shaft
        torque swings (docs/coupling.md measures it)."""
        want = self.n_in0()
        tol = self.p["n_in_tol"]
        if abs(n_in - want) <= tol * max(abs(want), 1e-12):
            return None
        return (f"the gear stage's input speed at the first step, n_in = {n_in:.6g} rpm, differs from the "
                f"rotor's n_rotor0 * ratio_up = {want:.6g} rpm by more than n_in_tol = {tol:g} (relative): set "
                f"the stage's n_0 to {want:.6g} rpm, or the shaft torque swings while the shaft's twist takes "
                "up the speed difference (docs/coupling.md)")

    def initialize(self, v: float, phi_in: float = 0.0) -> np.ndarray:
        """Start at n_rotor0 and pitch0, with the shaft twisted to carry the aerodynamic torque at wind v
        and the pitch controller's integrator preloaded so that it holds pitch0 at zero speed error; the
        rotor angle counted so that the angle coupling's twist (rotor angle - phi_in / ratio_up) starts at
        that twist with the stage's terminal angle phi_in [rad] at the start."""
        p = self.p
        w0 = p["n_rotor0"] * RPM
        b0 = min(p["pitch0"], p["pitch_max"])
        T_a, _, _ = self.aero_torque(w0, v, b0)
        th0 = T_a / p["k_shaft"]
        own_pi = p["pitch_source"] == 0 and p["Ki"] > 0
        self.x = np.array([w0, th0, b0, b0 / p["Ki"] if own_pi else 0.0,
                           th0 + float(phi_in) / p["ratio_up"]])
        self._stepped_phi = math.nan
        self.t_off_table, self._table_warning = 0.0, None
        return self.x

    def rhs(self, x, v: float, n_in: float, pitch_demand: float = 0.0) -> np.ndarray:
        """Time derivative of the state ``x`` at wind ``v``, the gearbox side's speed ``n_in`` [rpm] and the
        pitch demand [rad] (used with pitch_source 1)."""
        dx = np.empty(N_ROTOR_STATE)
        rotor_rhs_into(0.0, np.asarray(x, dtype=float), self.P,
                       np.array([float(v), float(n_in), float(pitch_demand)]), dx)
        return dx

    def gearbox_speed(self, n_in: float, omega_in_mean: float | None = None) -> float:
        """The stage's input speed [rpm] the shaft's gearbox side turns at over a step (times 1 / ratio_up):
        n_in (speed coupling) or the interval-mean speed (angle coupling)."""
        if self.coupling == ANGLE_COUPLING:
            return float(omega_in_mean) / RPM
        return float(n_in)

    def twist(self, phi_in: float | None = None) -> float:
        """The shaft's twist [rad]: the state theta (speed coupling); with the angle coupling rotor angle -
        phi_in / ratio_up, except for the phi_in the last step started from (no newer angle read since): then
        the state theta, the twist with the gearbox side moved on at the mean speed over the step."""
        if self.coupling == ANGLE_COUPLING and float(phi_in) != self._stepped_phi:
            return float(self.x[X_ANGLE] - float(phi_in) / self.p["ratio_up"])
        return float(self.x[1])

    def off_table(self, v: float) -> str | None:
        """None when the tip-speed ratio and the pitch are on the rotor table (or no table is used), else
        what is off it.  Off the table the lookup extrapolates Cp linearly in the tip-speed ratio and holds
        the pitch at the table's edge (rotor.cp_table): a limit of the model, counted and logged."""
        if self.table_range is None or v <= 0.0:
            return None
        lam, beta = self.x[0] * self.p["R"] / v, self.x[2]
        lo, hi, plo, phi = self.table_range
        if lo <= lam <= hi and plo <= beta <= phi:
            return None
        return (f"tip-speed ratio {lam:.4g} (rotor {self.x[0] / RPM:.4g} rpm, wind {v:.4g} m/s), pitch "
                f"{math.degrees(beta):.4g} deg: off the rotor table (tip-speed ratio [{lo:g}, {hi:g}], pitch "
                f"[{math.degrees(plo):g}, {math.degrees(phi):g}] deg); Cp is extrapolated linearly in the "
                "tip-speed ratio and the pitch held at the table's edge (Cp >= 0); t_off_table counts the time")

    def take_table_warning(self) -> str | None:
        """The first excursion off the table (once per run), for the slave to log."""
        msg, self._table_warning = self._table_warning, None
        return msg

    def advance(self, t: float, dt: float, v: float, n_in: float, phi_in: float | None = None,
                omega_in_mean: float | None = None, pitch_demand: float = 0.0,
                n_rotor_in: float | None = None) -> np.ndarray:
        """RK4 over [t, t + dt] in equal sub-steps no longer than ``h``; inputs held (the angle coupling's
        twist taken from the angles first, the gearbox side moving at omega_in_mean over the step; with the
        rotor in the stage, IN_STAGE, its speed n_rotor_in [rpm] taken first and held)."""
        if self.coupling == IN_STAGE:
            self.take_rotor_speed(n_rotor_in)
        off = self.off_table(v)
        if off is not None:
            if self.t_off_table == 0.0:
                self._table_warning = f"at t = {t:.6g} s: {off}"
            self.t_off_table += float(dt)
        n = max(1, int(math.ceil(dt / self.p["h"] - 1e-9)))       # equal sub-steps, none longer than h
        if self.coupling == ANGLE_COUPLING:
            self._stepped_phi = math.nan
            self.x[1] = self.twist(phi_in)
            self._stepped_phi = float(phi_in)
        x, _, ok = rk4_advance(ROTOR, self.x, 0.0, float(dt), float(dt) / n, self.P,
                               np.array([float(v), self.gearbox_speed(n_in, omega_in_mean), float(pitch_demand)]))
        if not ok:
            raise FloatingPointError(f"rotor state stopped being finite at t = {t + dt:.6g} s")
        self.x = x
        return x

    def take_rotor_speed(self, n_rotor_in: float | None) -> None:
        """IN_STAGE: the rotor's speed is the stage's (its n_rotor output) [rpm]; the state follows it."""
        if n_rotor_in is not None and math.isfinite(float(n_rotor_in)):
            self.x[0] = float(n_rotor_in) * RPM

    OUTPUTS = ("T_in", "n_rotor", "T_aero", "T_shaft", "P_aero", "P_loss", "P_damp", "E_shaft", "tsr", "Cp",
               "pitch", "t_off_table")
    OUTPUT_UNITS = {"T_in": "N.m", "n_rotor": "rpm", "T_aero": "N.m", "T_shaft": "N.m", "P_aero": "W",
                    "P_loss": "W", "P_damp": "W", "E_shaft": "J", "tsr": "1", "Cp": "1", "pitch": "rad",
                    "t_off_table": "s"}

    def outputs(self, v: float, n_in: float, phi_in: float | None = None,
                omega_in_mean: float | None = None) -> dict[str, float]:
        """The outputs at the current state with the inputs given (the shaft torque follows them at once: the
        twist of the angle coupling, the damper of both)."""
        p = self.p
        wr, _, beta, _, _ = self.x
        th = self.twist(phi_in)
        wg = self.gearbox_speed(n_in, omega_in_mean) * RPM / p["ratio_up"]
        T_a, lam, c = self.aero_torque(wr, v, beta)
        T_s = p["k_shaft"] * th + p["c_shaft"] * (wr - wg)
        if self.coupling == IN_STAGE:          # the stage holds the shaft: it reports its torque and losses
            T_s = th = wg = 0.0
        return {
            "T_in": p["eta_up"] * T_s / p["ratio_up"],
            "n_rotor": wr / RPM,
            "T_aero": T_a,
            "T_shaft": T_s,
            "P_aero": T_a * wr,
            "P_loss": (1.0 - p["eta_up"]) * T_s * wg,
            "P_damp": 0.0 if self.coupling == IN_STAGE else p["c_shaft"] * (wr - wg) ** 2,
            "E_shaft": 0.5 * p["k_shaft"] * th * th,
            "tsr": lam,
            "Cp": c,
            "pitch": beta,
            "t_off_table": self.t_off_table,
        }
