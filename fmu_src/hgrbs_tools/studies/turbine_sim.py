"""The reference turbine closed by ROSCO without FMI, and the same turbine in ``rosco.toolbox.sim.Sim``.

``simulate_turbine``: the physics package's rotor (the turbine's Cp table, the compliant low-speed shaft, the
pitch actuator), the gear stage as one rigid body (``hgrbs.turbine.RigidStage``, the generator rotor as its
``load.J``), the generator (first-order torque lag, efficiency) and ROSCO through the DrivetrainController's
own DISCON wrapper (``hgrbs_fmi.discon``), exchanged every ROSCO sample (0.01 s).

``simulate_rosco_sim``: ROSCO's own 1-DOF turbine (rigid drivetrain, explicit Euler, ideal pitch and torque
actuators, rosco's ``ControllerInterface``) fed the same rotor table, total inertia, gearbox ratio and
efficiencies and the same DISCON.IN: the independent reference of the checks (tests/test_turbine_sim.py).
"""
from __future__ import annotations

import contextlib
import ctypes
import io
import math
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

from hgrbs import turbine as tb
from hgrbs_fmi.discon import Discon, FortranConsole, library_path
from hgrbs_tools.turbine import definition as tu
from hgrbs_tools.turbine.definition import steady_start, turbine_parts

from hgrbs.units import RPM


def simulate_turbine(wind, t_end: float, n_rotor0: float, pitch0: float = 0.0, dt_: float = 0.01,
                     t: dict | None = None, log_dir: str | None = None, h: float = 2e-3) -> dict[str, np.ndarray]:
    """Closed loop of the turbine with ROSCO; ``wind(t)`` [m/s].  The parts exchange every ``h`` (the cut at
    the compliant low-speed shaft, one step late as in co-simulation: 10 ms is unstable with the WindPACT
    shaft, 1, 2 and 2.5 ms are stable; 2 ms by default), ROSCO samples every ``dt_``; recorded every ``dt_``.  Returns arrays: t, v, n_rotor [rpm], pitch
    [rad], T_gen [N.m], P_el [W], T_shaft [N.m], T_aero [N.m]."""
    t = t or tu.read_turbine()
    rp, stage, gp = turbine_parts(t)
    rp = {**rp, "n_rotor0": n_rotor0, "pitch0": pitch0}
    Rt = tb.Rotor(rp, stage)
    St = tb.RigidStage(stage, Rt.n_in0())
    Gn = tb.Generator({**gp, "n_gen0": n_rotor0 * Rt.G})
    v = float(wind(0.0))
    Rt.initialize(v)
    tmp = tempfile.mkdtemp(prefix="hgrbs_turbine_") if log_dir is None else None
    ctl = Discon(tu.ROSCO_DIR / tu.DISCON_IN, Path(log_dir or tmp) / "turbine", dt_)

    def measured(so, T_gen, pitch):
        w_gen = so["n_out"] * RPM
        return {"w_gen": w_gen, "w_rotor": Rt.x[0], "v": v, "pitch": pitch, "T_gen": T_gen,
                "P_gen": gp["eta_gen"] * T_gen * w_gen}

    so = St.outputs()
    T0 = Rt.outputs(v, so["n_in"])["T_shaft"] * rp["eta_up"] / Rt.G       # the torque that holds the speed
    ctl.start(0.0, measured(so, T0, pitch0))
    Gn.start(ctl.torque)
    n = int(round(t_end / dt_))
    keys = ("t", "v", "n_rotor", "pitch", "T_gen", "P_el", "T_shaft", "T_aero", "E_kin", "E_shaft", "W_aero",
            "W_el", "W_loss")
    rec = {k: np.empty(n + 1) for k in keys}
    J_r = rp["J_rotor"]
    W = {"aero": 0.0, "el": 0.0, "loss": 0.0}     # trapezoid integrals over the exchange steps

    def store(k, tk, ro, go):
        rec["t"][k], rec["v"][k] = tk, v
        rec["n_rotor"][k], rec["pitch"][k] = ro["n_rotor"], ro["pitch"]
        rec["T_gen"][k], rec["P_el"][k] = go["T_gen"], go["P_el"]
        rec["T_shaft"][k], rec["T_aero"][k] = ro["T_shaft"], ro["T_aero"]
        rec["E_kin"][k] = 0.5 * J_r * Rt.x[0] ** 2 + St.kinetic_energy()
        rec["E_shaft"][k] = ro["E_shaft"]
        rec["W_aero"][k], rec["W_el"][k], rec["W_loss"][k] = W["aero"], W["el"], W["loss"]

    def losses(ro, go):          # upstream stages, shaft damper, generator
        return ro["P_loss"] + ro["P_damp"] + (go["P_gen"] - go["P_el"])

    m = int(round(dt_ / h))
    if abs(m * h - dt_) > 1e-12 * dt_:
        raise ValueError(f"h = {h!r} s must divide the controller's sample time {dt_!r} s")
    try:
        ro, go = Rt.outputs(v, so["n_in"]), Gn.outputs(so["n_out"], ctl.torque)
        store(0, 0.0, ro, go)
        for k in range(n):
            for j in range(m):
                tk = k * dt_ + j * h
                if k > 0 and j == 0:
                    ctl.sample(k * dt_, measured(so, go["T_gen"], ro["pitch"]))
                Rt.advance(tk, h, v, so["n_in"], pitch_demand=ctl.pitch)
                Gn.advance(h, so["n_out"], ctl.torque)
                St.advance(h, ro["T_in"], go["T_gen"])
                p0 = (ro["P_aero"], go["P_el"], losses(ro, go))
                v = float(wind(tk + h))
                so = St.outputs()
                ro, go = Rt.outputs(v, so["n_in"]), Gn.outputs(so["n_out"], ctl.torque)
                W["aero"] += 0.5 * h * (p0[0] + ro["P_aero"])
                W["el"] += 0.5 * h * (p0[1] + go["P_el"])
                W["loss"] += 0.5 * h * (p0[2] + losses(ro, go))
            store(k + 1, (k + 1) * dt_, ro, go)
    finally:
        ctl.close(t_end, measured(so, 0.0, 0.0))
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)
    return rec


def _cache_interpolants(tb) -> None:
    """rosco's ``RotorPerformance.interp_surface`` builds its RectBivariateSpline at every call (two per Sim
    step, most of Sim's time); the same spline built once gives the same numbers."""
    from scipy.interpolate import RectBivariateSpline
    for perf in (tb.Cp, tb.Cq, tb.Ct):
        spl = RectBivariateSpline(perf.pitch_initial_rad, perf.TSR_initial, perf.performance_table.T)
        perf.interp_surface = (lambda f: lambda pitch, TSR: np.squeeze(f(pitch, TSR).T))(spl)


STEADY_WINDS = (5.0, 8.0, 11.0, 14.0, 18.0, 22.0)


def simulate_system(ssp, v: float, t_end: float, dt_: float = 0.01, step: float = 1e-3) -> dict[str, np.ndarray]:
    """The SSP system (build/Drivetrain.ssp: five FMUs, the 22-DOF stage, the project's runner) at steady wind
    v from the table's steady state (systems.turbine_case_values), recorded every ``dt_``: t, n_rotor,
    pitch, T_gen, P_el (the keys of :func:`simulate_turbine`)."""
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(v, i_ref=0.0)
    vals["GearStage.life.online"] = (0, "1", "Integer")          # not what a steady comparison reads
    rec = {"Rotor.n_rotor": "n_rotor", "Rotor.pitch": "pitch", "Generator.T_gen": "T_gen", "Generator.P_el": "P_el"}
    t, r = run_ssp(ssp, t_end, step, values=vals, record=list(rec), record_every=int(round(dt_ / step)))
    return {"t": t, **{k: r[n] for n, k in rec.items()}}


def steady_duration(v: float, t_ours: float, t: dict | None = None) -> float:
    """How long our side of a steady comparison runs: region 2.5 (rated speed, below rated power) 2.5x longer,
    where ROSCO's torque PI winds up from its own start value with a time constant of ~10 s."""
    t = t or tu.read_turbine()
    tb = tu.rosco_turbine(t)
    v_speed = t["rated_rotor_speed_rad_s"] * t["rotor_radius"] / tb.TSR_operational
    return 2.5 * t_ours if v_speed < v < tu.rated_wind_speed(t) else t_ours


def compare_steady(winds=STEADY_WINDS, t_ours: float = 30.0, t_sim: float = 150.0, avg: float = 10.0,
                   system=None):
    """Steady-wind means of the last ``avg`` s: (wind, ours dict, sim dict) per wind.  Ours is the turbine
    without FMI (:func:`simulate_turbine`), or with ``system`` (an SSP path) the SSP system
    (:func:`simulate_system`)."""
    t = tu.read_turbine()
    out = []
    for v in winds:
        n0, b0 = steady_start(v, t)
        tv = steady_duration(v, t_ours, t)
        a = (simulate_system(system, v, tv) if system is not None
             else simulate_turbine(lambda _t: v, tv, n0, b0, t=t))
        b = simulate_rosco_sim(lambda _t: v, t_sim, n0, b0, t=t)
        k = int(round(avg / 0.01))
        mean = lambda r: {q: float(np.mean(r[q][-k:])) for q in ("n_rotor", "pitch", "T_gen", "P_el")}  # noqa: E731
        out.append((v, mean(a), mean(b)))
    return out


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(prog="python -m hgrbs_tools.studies.turbine_sim",
                                 description="steady winds: the turbine with ROSCO against rosco.toolbox.sim.Sim")
    ap.add_argument("--winds", type=float, nargs="+", default=None,
                    help=f"mean winds [m/s] (default: steady {' '.join(f'{v:g}' for v in STEADY_WINDS)}; "
                         f"--turbulent {' '.join(f'{v:g}' for v in OVERSPEED_WINDS + REGION2_WINDS)})")
    ap.add_argument("--t-ours", type=float, default=60.0)
    ap.add_argument("--t-sim", type=float, default=200.0)
    ap.add_argument("--system", type=Path, default=None, metavar="SSP",
                    help="ours through the SSP system (e.g. build/Drivetrain.ssp) instead of the turbine without FMI")
    ap.add_argument("--turbulent", action="store_true",
                    help="class-A turbulence (the system's pyconturb wind): Sim's peak rotor speed, lowest tip-speed "
                         "ratio and mean power per wind and seed (with --system: the system's peak beside it)")
    ap.add_argument("--seeds", type=int, nargs="+", default=list(SEEDS))
    ap.add_argument("--record", type=float, default=600.0, help="--turbulent: record after 30 s [s] (default 600)")
    ap.add_argument("--discon", type=Path, default=None, help="--turbulent: Sim's DISCON.IN (default: the committed)")
    ap.add_argument("--hub", action="store_true",
                    help="--turbulent: the hub-point wind (Wind.field 0) instead of the rotor-effective wind")
    ap.add_argument("--rotor-inertia", type=float, default=None,
                    help="--turbulent: Sim's rotor inertia [kg.m2] (default turbine.yaml's; the controller unchanged)")
    a = ap.parse_args(argv)
    if a.turbulent:
        return _turbulent_table(a)
    a.winds = a.winds or list(STEADY_WINDS)
    print("| v [m/s] | rotor [rpm] ours / Sim | pitch [deg] ours / Sim | T_gen [N.m] ours / Sim | P_el [kW] ours / Sim |")
    print("|---|---|---|---|---|")
    for v, o, s in compare_steady(a.winds, a.t_ours, a.t_sim, system=a.system):
        print(f"| {v:g} | {o['n_rotor']:.4f} / {s['n_rotor']:.4f} | {math.degrees(o['pitch']):.3f} / "
              f"{math.degrees(s['pitch']):.3f} | {o['T_gen']:.1f} / {s['T_gen']:.1f} | "
              f"{o['P_el'] / 1e3:.2f} / {s['P_el'] / 1e3:.2f} |")
    return 0


def _turbulent_table(a) -> int:
    t = tu.read_turbine()
    if a.rotor_inertia is not None:
        t = {**t, "rotor_inertia": float(a.rotor_inertia)}
    head = "| v [m/s] | seed | Sim peak [rpm] | overspeed | lowest TSR | stalled [s] | mean P_el [kW] |"
    print(head + (" system peak [rpm] | system / Sim - 1 |" if a.system else ""))
    print("|---" * (head.count("|") - 1 + (2 if a.system else 0)) + "|")
    for v in a.winds or list(OVERSPEED_WINDS + REGION2_WINDS):
        for seed in a.seeds:
            field = 0 if a.hub else None
            r = turbulent_sim(v, seed, a.record, discon=a.discon, t=t, field=field)
            row = (f"| {v:g} | {seed} | {r['peak_rpm']:.2f} | {r['overspeed']:+.1%} | {r['min_tsr']:.2f} | "
                   f"{r['t_stall']:.1f} | {r['mean_P'] / 1e3:.1f} |")
            if a.system:
                y = turbulent_system(a.system, v, seed, a.record, field=field)
                row += f" {y['peak_rpm']:.2f} | {y['peak_rpm'] / r['peak_rpm'] - 1:+.2%} |"
            print(row, flush=True)
    return 0


def simulate_rosco_sim(wind, t_end: float, n_rotor0: float, pitch0: float = 0.0, dt_: float = 0.01,
                       t: dict | None = None, discon: Path | None = None) -> dict[str, np.ndarray]:
    """``rosco.toolbox.sim.Sim`` of the same turbine (its own ControllerInterface on a private copy of the
    library, its files in a temporary folder).  ``t``: the plant (turbine.yaml's values, e.g. another rotor
    inertia); ``discon``: the controller's DISCON.IN (default: the committed one).  Returns t, v, n_rotor [rpm],
    pitch [rad], T_gen, P_el."""
    from rosco.toolbox.control_interface import ControllerInterface
    from rosco.toolbox.sim import Sim
    t = t or tu.read_turbine()
    tb = tu.rosco_turbine(t)
    _cache_interpolants(tb)
    tmp = Path(tempfile.mkdtemp(prefix="hgrbs_rosco_sim_"))
    try:
        src = library_path()
        (tmp / "inst" / "lib").mkdir(parents=True)
        libs = src.parent.parent.parent / "rosco.libs"
        if libs.is_dir():
            os.symlink(libs, tmp / "rosco.libs")
        lib = tmp / "inst" / "lib" / src.name
        shutil.copy2(src, lib)
        ta = np.arange(0.0, t_end + 0.5 * dt_, dt_)
        ws = np.array([float(wind(x)) for x in ta])
        def run():
            ci = ControllerInterface(str(lib), param_filename=str(discon or tu.ROSCO_DIR / tu.DISCON_IN), DT=dt_,
                                     sim_name=str(tmp / "sim"), pitch=math.degrees(pitch0))
            sim = Sim(tb, ci)
            sim.sim_ws_series(ta, ws, rotor_rpm_init=n_rotor0, init_pitch=math.degrees(pitch0), make_plots=False)
            return sim

        # rosco's Python prints, and its Fortran console (the library's banner and warnings on fd 1, buffered by
        # gfortran when stdout is a file): both into the run's own log, never to the host's stdout at exit
        # (the controller FMU's capture, hgrbs_fmi.discon.FortranConsole, on this private copy's runtime)
        console = FortranConsole(ctypes.CDLL(str(lib)), tmp / "rosco_sim.RO.log")
        out = {}
        try:
            with contextlib.redirect_stdout(io.StringIO()):
                console.call(lambda: out.setdefault("sim", run()))
        finally:
            console.close()
        s = out["sim"]
        return {"t": ta, "v": ws, "n_rotor": s.rot_speed / RPM, "pitch": s.bld_pitch, "T_gen": s.gen_torque,
                "P_el": s.gen_power}
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


# ---- turbulence: the peaks of the closed loop, Sim against the SSP system in the same pyconturb wind -------
OVERSPEED_WINDS = (14.0, 18.0, 22.0, 24.0)     # above rated: where the pitch loop has to hold the speed
REGION2_WINDS = (6.0, 8.0, 10.0)               # below rated: the energy the torque loop and peak shaving leave
SEEDS = (1, 2, 3, 4, 5, 6)                     # IEC 61400-1 DLC 1.2: six 10-min seeds a bin
STALL_TSR = 2.0
"""Below this tip-speed ratio (against the hub wind) the rotor is called stalled: the table's lowest, where
every pitch's Cp is near 0 (the old tuning's lulls above rated took it to ~1.5 with the torque at 0).  Above
rated the normal tip-speed ratio is already low (3.1 at 24 m/s, rated speed), so a fraction of TSR_opt is not
a stall criterion there."""


def turbulent_stats(t_, n_rotor, v, P_el, transient: float, t: dict | None = None) -> dict:
    """Of a turbulent record after ``transient`` s: the peak rotor speed [rpm] and the overspeed (peak / rated
    - 1), the lowest rotor speed, the lowest tip-speed ratio against the hub wind, the time below STALL_TSR
    [s], and the mean electrical power [W]."""
    t = t or tu.read_turbine()
    t_, n, v, P = (np.asarray(x, float) for x in (t_, n_rotor, v, P_el))
    k = t_ >= transient - 1e-9
    tsr = n[k] * RPM * t["rotor_radius"] / np.maximum(v[k], 0.1)
    step = float(np.median(np.diff(t_)))
    return {"peak_rpm": float(n[k].max()), "overspeed": float(n[k].max() / t["rated_rotor_speed"] - 1.0),
            "min_rpm": float(n[k].min()), "min_tsr": float(tsr.min()),
            "t_stall": float(np.count_nonzero(tsr < STALL_TSR) * step), "mean_P": float(P[k].mean())}


def turbulent_wind(v: float, seed: int, t: dict | None = None, i_ref: float | None = None, field: int | None = None):
    """The system's wind (hgrbs.turbine.Wind with systems.turbine_case_values' settings: the same pyconturb
    series the Wind FMU plays for this mean wind and seed); ``field`` 0 the hub point, 1 the rotor-effective
    wind (default: the Wind's own, 1)."""
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = turbine_case_values(v, seed=seed, i_ref=i_ref, t=t, field=field)
    return tb.Wind({k.split(".", 1)[1]: x[0] for k, x in vals.items() if k.startswith("Wind.")})


def turbulent_sim(v: float, seed: int, record: float = 600.0, transient: float = 30.0, discon=None,
                  t: dict | None = None, field: int | None = None) -> dict:
    """rosco.toolbox.sim.Sim over ``transient + record`` s of the system's turbulent wind at mean ``v``, seed
    ``seed``, from the system's start (the table's steady state at v): :func:`turbulent_stats` of it, with
    the record (``rec``)."""
    t = t or tu.read_turbine()
    w = turbulent_wind(v, seed, t, field=field)
    n0, b0 = steady_start(v, t)
    r = simulate_rosco_sim(w.speed, transient + record, n0, b0, t=t, discon=discon)
    return {**turbulent_stats(r["t"], r["n_rotor"], r["v"], r["P_el"], transient, t), "rec": r}


def turbulent_system(ssp, v: float, seed: int, record: float = 600.0, transient: float = 30.0,
                     step: float = 1e-3, extra: dict | None = None, field: int | None = None) -> dict:
    """The SSP system over ``transient + record`` s of its turbulent wind at mean ``v``, seed ``seed``
    (systems.turbine_case_values with its ``field``, ``extra`` further values), recorded every 10 ms:
    :func:`turbulent_stats`."""
    from hgrbs.ssv import write_ssv
    from hgrbs_tools.hosts.ssp_runner import run_ssp
    from hgrbs_tools.systems.ssp import turbine_case_values
    vals = {**turbine_case_values(v, seed=seed, field=field), **(extra or {})}
    vals.setdefault("GearStage.life.online", (0, "1", "Integer"))
    with tempfile.TemporaryDirectory() as tmp:
        ssv = write_ssv(Path(tmp) / "turbulent.ssv", vals, name="turbulent")
        rec = ("Rotor.n_rotor", "Wind.v", "Generator.P_el", "Rotor.pitch")
        tt, r = run_ssp(ssp, transient + record, step, ssv=[ssv], record=list(rec), record_every=int(round(0.01 / step)))
    out = turbulent_stats(tt, r["Rotor.n_rotor"], r["Wind.v"], r["Generator.P_el"], transient)
    return {**out, "rec": {"t": tt, "n_rotor": r["Rotor.n_rotor"], "v": r["Wind.v"], "P_el": r["Generator.P_el"],
                           "pitch": r["Rotor.pitch"]}}


if __name__ == "__main__":
    import sys
    sys.exit(main())
