"""The reference turbine around the gear stage, defined once in ``ssp/Drivetrain/turbine.yaml`` (every value
with its source; docs/turbine.md says what the turbine is), and its ROSCO controller tuned by rosco.toolbox.

    python -m hgrbs_tools.turbine.definition            # regenerate ssp/Drivetrain/rosco/{tuning.yaml, DISCON.IN, Cp_Ct_Cq.txt}
    python -m hgrbs_tools.turbine.definition --check    # regenerate into a temporary folder and compare (exit 1 if off)

This is tooling (it imports rosco); the physics package never does.  The rotor performance table is read with
rosco.toolbox's own reader (``utilities.load_from_txt``) and its optimum with ``turbine.RotorPerformance``.
"""
from __future__ import annotations

import argparse
import contextlib
import io
import math
import re
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

from hgrbs_tools.common.paths import SRC, TURBINE_DIR
TURBINE_YAML = TURBINE_DIR / "turbine.yaml"
ROSCO_DIR = TURBINE_DIR / "rosco"
TUNING_YAML = "tuning.yaml"
DISCON_IN = "DISCON.IN"
PERF_TXT = "Cp_Ct_Cq.txt"
PHYSICS_TABLE = SRC / "hgrbs" / "turbine" / "rotor_performance.csv"   # the rotor's copy (no rosco in hgrbs)
from hgrbs.units import RPM


def _number(x):
    """YAML 1.1 (PyYAML) reads 1.5e6 as a string: numbers written that way are numbers."""
    if isinstance(x, str):
        try:
            return float(x)
        except ValueError:
            return x
    return x


def read_turbine(path: Path = TURBINE_YAML) -> dict:
    """The turbine's values by name (SI: the file's rpm converted to rad/s under ``*_rad_s`` keys too), with
    ``sources`` (name -> source text) and the raw ``controller`` section.  Every entry must carry a source."""
    raw = yaml.safe_load(Path(path).read_text())
    out, sources = {}, {}
    for k, v in raw.items():
        if isinstance(v, dict) and "value" in v:
            if not v.get("source"):
                raise ValueError(f"{path}: '{k}' has no source")
            out[k] = _number(v["value"])
            sources[k] = v["source"]
    out["rotor_performance"] = raw["rotor_performance"]
    out["controller"] = dict(raw["controller"])
    out["name"] = raw["name"]
    out["sources"] = sources
    out["path"] = Path(path)
    out["rated_rotor_speed_rad_s"] = out["rated_rotor_speed"] * RPM
    return out


def performance_file(t: dict) -> Path:
    return t["path"].parent / t["rotor_performance"]["file"]


def published_performance(t: dict | None = None):
    """(pitch [rad], tsr, Cp, Ct, Cq) of the published table (NREL's), read by rosco.toolbox."""
    from rosco.toolbox.utilities import load_from_txt
    t = t or read_turbine()
    with contextlib.redirect_stdout(io.StringIO()):       # rosco prints "Loading rotor performance ..."
        return load_from_txt(str(performance_file(t)))


def extended_performance(published, bem):
    """The published table continued past its edges with the same rotor's BEM surface (``hgrbs_tools.turbine.bem``):
    NREL's numbers wherever NREL gives one; outside, the published value at the nearest edge point plus the BEM
    surface's change from that point, Cp(l, b) = Cp_pub(l_e, b_e) + Cp_bem(l, b) - Cp_bem(l_e, b_e) (continuous
    across the edge; the BEM's own offset there is <= 0.0064 in Cp).  Cq = Cp / tsr outside.  ``bem`` is
    (tsr, pitch [deg], cp, ct) on a grid that holds the published grid's points (to 4 digits, rosco's format)."""
    p, tsr, cp, ct, cq = published
    b_tsr, b_pitch, b_cp, b_ct = bem
    i0 = int(np.argmin(np.abs(b_tsr - tsr[0])))
    j1 = int(np.argmin(np.abs(b_pitch - math.degrees(p[-1]))))
    if (not np.allclose(b_tsr[i0:i0 + len(tsr)], tsr, atol=6e-3)
            or not np.allclose(b_pitch[j1 - len(p) + 1:j1 + 1], np.degrees(p), atol=6e-3)):
        raise ValueError("the BEM grid does not hold the published table's grid")
    if i0 + len(tsr) != len(b_tsr) or j1 - len(p) + 1 != 0:
        raise ValueError("the BEM grid extends the published one below in tip-speed ratio and above in pitch only")
    n_t, n_p = len(b_tsr), len(b_pitch)
    ii = np.clip(np.arange(n_t), i0, n_t - 1)          # the nearest published row / column of every BEM point
    jj = np.clip(np.arange(n_p), 0, j1)
    out = []
    for pub, surf in ((cp, b_cp), (ct, b_ct)):
        edge = pub[ii[:, None] - i0, jj[None, :]]
        x = edge + surf - surf[ii[:, None], jj[None, :]]
        x[i0:, :j1 + 1] = pub
        out.append(x)
    tsr_x = np.concatenate([b_tsr[:i0], tsr])
    cq_x = out[0] / tsr_x[:, None]
    cq_x[i0:, :j1 + 1] = cq
    pitch = np.concatenate([p, np.radians(b_pitch[j1 + 1:])])
    return pitch, tsr_x, out[0], out[1], cq_x


def rotor_performance(t: dict | None = None):
    """(pitch [rad], tsr, Cp, Ct, Cq) of the turbine's rotor: the published table, continued by the BEM surface
    when turbine.yaml's ``rotor_performance`` names one (``extension``)."""
    from hgrbs_tools.turbine import bem
    t = t or read_turbine()
    pub = published_performance(t)
    ext = t["rotor_performance"].get("extension")
    if not ext:
        return pub
    return extended_performance(pub, bem.read(t["path"].parent / ext["file"]))


def gearbox_ratio(t: dict, stage_ratio: float | None = None) -> float:
    """Rotor to generator: ratio_up times the gear stage's z1/z2."""
    if stage_ratio is None:
        from hgrbs import Parameters
        stage_ratio = Parameters().ratio
    return t["ratio_up"] * stage_ratio


def rosco_turbine(t: dict | None = None, stage_ratio: float | None = None):
    """A ``rosco.toolbox.turbine.Turbine`` of this turbine, with the attributes its ``load_from_fast`` would
    set from an OpenFAST model (we have no OpenFAST model: the values come from turbine.yaml)."""
    from rosco.toolbox.turbine import RotorPerformance, Turbine
    t = t or read_turbine()
    tp = {"rotor_inertia": t["rotor_inertia"], "rated_rotor_speed": t["rated_rotor_speed_rad_s"],
          "v_min": t["cut_in"], "v_rated": rated_wind_speed(t), "v_max": t["cut_out"],
          "max_pitch_rate": t["max_pitch_rate"], "max_torque_rate": t["max_torque_rate"],
          "rated_power": t["rated_power"], "bld_edgewise_freq": t["bld_edgewise_freq"],
          "bld_flapwise_freq": t["bld_flapwise_freq"], "TSR_operational": 0}
    with contextlib.redirect_stdout(io.StringIO()):
        tb = Turbine(tp)
    tb.TurbineName = t["name"]
    tb.TipRad = tb.rotor_radius = t["rotor_radius"]
    tb.Rhub = t["hub_radius"]
    tb.hubHt = tb.TowerHt = t["hub_height"]
    tb.NumBl = t["number_of_blades"]
    tb.shearExp = 0.2
    tb.rho = t["rho_air"]
    tb.mu = 1.81e-5
    tb.Ng = gearbox_ratio(t, stage_ratio)
    tb.GenEff = 100.0 * t["generator_efficiency"]         # rosco keeps efficiencies in percent
    tb.GBoxEff = 100.0 * t["eta_up"]
    tb.DTTorSpr = t["lss_stiffness"]
    tb.generator_inertia = t["generator_inertia"]
    tb.tilt = tb.precone = tb.yaw = 0.0
    tb.J = t["rotor_inertia"] + t["generator_inertia"] * tb.Ng ** 2
    tb.rated_torque = t["rated_power"] / (t["generator_efficiency"] * t["rated_rotor_speed_rad_s"] * tb.Ng)
    p, tsr, cp, ct, cq = rotor_performance(t)
    tb.pitch_initial_rad, tb.TSR_initial, tb.Cp_table, tb.Ct_table, tb.Cq_table = p, tsr, cp, ct, cq
    tb.Cp = RotorPerformance(cp, p, tsr)
    tb.Ct = RotorPerformance(ct, p, tsr)
    tb.Cq = RotorPerformance(cq, p, tsr)
    tb.TSR_operational = tb.Cp.TSR_opt
    tb.Cp_operational = tb.Cp.interp_surface(tb.Cp.pitch_opt, tb.TSR_operational)
    tb.rotor_performance_filename = PERF_TXT
    return tb


def rated_wind_speed(t: dict) -> float:
    """The wind speed at which the rotor at rated speed and the table's optimal pitch delivers rated
    electrical power (upstream and generator efficiencies): found on the table, not given."""
    from rosco.toolbox.turbine import RotorPerformance
    from scipy.optimize import brentq
    p, tsr, cp, _, _ = rotor_performance(t)
    rp = RotorPerformance(cp, p, tsr)
    R, w = t["rotor_radius"], t["rated_rotor_speed_rad_s"]
    eta = t["eta_up"] * t["generator_efficiency"]

    def surplus(v):
        c = float(rp.interp_surface(rp.pitch_opt, w * R / v))
        return 0.5 * t["rho_air"] * math.pi * R * R * v ** 3 * c * eta - t["rated_power"]
    return float(brentq(surplus, 6.0, 20.0, xtol=1e-6))


# ---- the turbine's parts for hgrbs.turbine and its steady start (the SSP system and the checks) ----
def turbine_parts(t: dict | None = None):
    """(rotor params, stage Parameters, generator params) of the turbine for hgrbs.turbine."""
    t = t or read_turbine()
    rotor = {"R": t["rotor_radius"], "rho_air": t["rho_air"], "J_rotor": t["rotor_inertia"],
             "k_shaft": t["lss_stiffness"], "c_shaft": t["lss_damping"], "ratio_up": t["ratio_up"],
             "eta_up": t["eta_up"], "cp_model": 1, "pitch_source": 1, "pitch_rate": t["max_pitch_rate"],
             "pitch_max": 1.57, "pitch_tau": 0.05, "h": 0.005}
    from hgrbs import Parameters
    stage = Parameters({"load.J": t["generator_inertia"]})
    gen = {"torque_source": 1, "tau_T": t["generator_torque_lag"], "eta_gen": t["generator_efficiency"],
           "P_rated": t["rated_power"]}
    return rotor, stage, gen


def steady_start(v: float, t: dict | None = None) -> tuple[float, float]:
    """A start near the steady state at wind v: (rotor speed [rpm], pitch [rad]) from the table (optimal
    tip-speed ratio below rated speed; above rated, the pitch that gives rated power at rated speed)."""
    from scipy.optimize import brentq
    t = t or read_turbine()
    tb = rosco_turbine(t)
    R, w = t["rotor_radius"], t["rated_rotor_speed_rad_s"]
    n = min(tb.TSR_operational * v / R, w) / RPM
    if v <= rated_wind_speed(t):
        return n, 0.0
    P_aero = t["rated_power"] / (t["eta_up"] * t["generator_efficiency"])
    lam = w * R / v

    def surplus(b):
        return 0.5 * t["rho_air"] * math.pi * R * R * v ** 3 * float(tb.Cp.interp_surface(b, lam)) - P_aero
    return n, float(brentq(surplus, tb.Cp.pitch_opt, 0.6))


# ---- the turbine's energy budget over a recorded run of ssp/Drivetrain -----------------------------------
ENERGY_CHANNELS = ("Rotor.P_aero", "Rotor.P_loss", "Rotor.P_damp", "Rotor.n_rotor", "Rotor.E_shaft",
                   "Generator.P_gen", "Generator.P_el", "GearStage.energy.port_work", "GearStage.energy.dissipated")


def energy_balance(t, rec, J_rotor: float) -> dict:
    """The turbine's energy budget [J] of a run recorded at every communication step (``rec``: the
    ENERGY_CHANNELS over ``t``): the aerodynamic work, the electrical energy, the losses (upstream stages,
    shaft damper, generator, the stage's dampers), the changes of the stored energies (rotor kinetic, shaft
    strain, the stage's kinetic and elastic, generator rotor included: its port work less its dissipation),
    and the residual of aerodynamic work = electrical energy + losses + stored, relative to the aerodynamic
    work.  Powers are integrated with the trapezoid rule except the generator's: the air-gap torque of a step
    is the one the stage's output carried over it, so its power closes the step (sample k+1 stands for the
    interval k..k+1, the interval statistics' rule)."""
    from scipy.integrate import trapezoid
    t = np.asarray(t, float)
    g = {k: np.asarray(rec[k], float) for k in ENERGY_CHANNELS}
    dt = np.diff(t)
    wr = g["Rotor.n_rotor"] * RPM
    ke = 0.5 * J_rotor * wr ** 2
    out = {
        "aero": float(trapezoid(g["Rotor.P_aero"], t)),
        "electrical": float(np.sum(g["Generator.P_el"][1:] * dt)),
        "loss_upstream": float(trapezoid(g["Rotor.P_loss"], t)),
        "loss_shaft_damper": float(trapezoid(g["Rotor.P_damp"], t)),
        "loss_generator": float(np.sum((g["Generator.P_gen"][1:] - g["Generator.P_el"][1:]) * dt)),
        "loss_stage": float(g["GearStage.energy.dissipated"][-1] - g["GearStage.energy.dissipated"][0]),
        "stored_rotor": float(ke[-1] - ke[0]),
        "stored_shaft": float(g["Rotor.E_shaft"][-1] - g["Rotor.E_shaft"][0]),
        "stored_stage": float((g["GearStage.energy.port_work"][-1] - g["GearStage.energy.port_work"][0])
                              - (g["GearStage.energy.dissipated"][-1] - g["GearStage.energy.dissipated"][0])),
    }
    out["losses"] = out["loss_upstream"] + out["loss_shaft_damper"] + out["loss_generator"] + out["loss_stage"]
    out["stored"] = out["stored_rotor"] + out["stored_shaft"] + out["stored_stage"]
    out["residual"] = (out["aero"] - out["electrical"] - out["losses"] - out["stored"]) / out["aero"]
    return out


def tuning_yaml(t: dict | None = None) -> dict:
    """The rosco.toolbox tuning input (its schema: turbine_params, controller_params, path_params)."""
    t = t or read_turbine()
    c = {k: v for k, v in t["controller"].items() if k not in ("source", "DT", "overspeed_trip")}
    # the safety system's trip, written once (turbine.yaml's controller.overspeed_trip, over rated speed):
    # ROSCO's shutdown on the generator speed at that fraction over the rated generator speed
    c["DISCON"] = {**c.get("DISCON", {}), "SD_MaxGenSpd": round(
        (1.0 + float(t["controller"]["overspeed_trip"])) * t["rated_rotor_speed_rad_s"] * gearbox_ratio(t), 4)}
    return {
        "path_params": {"FAST_InputFile": "none (turbine.yaml; no OpenFAST model)", "FAST_directory": ".",
                        "rotor_performance_filename": PERF_TXT},
        "turbine_params": {"rotor_inertia": t["rotor_inertia"], "rated_rotor_speed": t["rated_rotor_speed_rad_s"],
                           "v_min": t["cut_in"], "v_rated": round(rated_wind_speed(t), 4), "v_max": t["cut_out"],
                           "max_pitch_rate": t["max_pitch_rate"], "max_torque_rate": t["max_torque_rate"],
                           "rated_power": t["rated_power"], "bld_edgewise_freq": t["bld_edgewise_freq"],
                           "bld_flapwise_freq": t["bld_flapwise_freq"], "TSR_operational": 0},
        "controller_params": {"LoggingLevel": 0, **c},
    }


def write_physics_table(t: dict | None = None, path: Path = PHYSICS_TABLE) -> Path:
    """The Cp surface for the physics package's rotor (hgrbs.turbine.rotor_model.read_table: CSV, first row the pitch
    angles [rad], then per tip-speed ratio its Cp row), read from the turbine's table by rosco.toolbox."""
    t = t or read_turbine()
    p, tsr, cp, _, _ = rotor_performance(t)
    rows = [",".join(["nan"] + [repr(float(x)) for x in p])]
    rows += [",".join([repr(float(tsr[i]))] + [repr(float(x)) for x in cp[i]]) for i in range(len(tsr))]
    head = (f"# Cp(tsr, pitch) of {t['rotor_performance']['file']} (first row: pitch [rad]; then tsr, Cp...), "
            "written by python -m hgrbs_tools.turbine.definition from ssp/Drivetrain/turbine.yaml\n")
    Path(path).write_text(head + "\n".join(rows) + "\n")
    return Path(path)


def tune(t: dict | None = None, dest: Path = ROSCO_DIR, quiet: bool = True):
    """Tune ROSCO for the turbine (rosco.toolbox ``Controller.tune_controller``) and write the tuning YAML,
    DISCON.IN and its rotor performance file into ``dest``.  Returns (turbine, controller)."""
    from rosco.toolbox.controller import Controller
    from rosco.toolbox.inputs.validation import load_rosco_yaml
    from rosco.toolbox.utilities import write_DISCON, write_rotor_performance
    t = t or read_turbine()
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    header = ("# rosco.toolbox tuning input of the hgrbs reference turbine: written by python -m "
              "hgrbs_tools.turbine.definition from ssp/Drivetrain/turbine.yaml (edit that file, not this one)\n")
    (dest / TUNING_YAML).write_text(header + yaml.safe_dump(tuning_yaml(t), sort_keys=False))
    sink = io.StringIO()
    with contextlib.redirect_stdout(sink) if quiet else contextlib.nullcontext():
        inps = load_rosco_yaml(str(dest / TUNING_YAML))
        tb = rosco_turbine(t)
        tb.v_rated = inps["turbine_params"]["v_rated"]
        ctl = Controller(inps["controller_params"])
        ctl.tune_controller(tb)
        write_rotor_performance(tb, txt_filename=str(dest / PERF_TXT))
        write_DISCON(tb, ctl, param_file=str(dest / DISCON_IN), txt_filename=PERF_TXT)
    return tb, ctl


def _undated(text: str) -> str:
    """A ROSCO file without the date rosco.toolbox's writers put in its header ("... tuning logic on 12/24/26",
    "Written on Dec-24-26 ..."): the check compares what the files say, not the day they were written."""
    return re.sub(r"(tuning logic on|Written on) \S+", r"\1 <date>", text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m hgrbs_tools.turbine.definition", description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="regenerate into a temporary folder and compare")
    a = ap.parse_args(argv)
    if not a.check:
        write_physics_table()
        tb, ctl = tune()
        print(f"wrote {ROSCO_DIR}/{{{TUNING_YAML}, {DISCON_IN}, {PERF_TXT}}}: rated wind {tb.v_rated:.3f} m/s, "
              f"TSR_opt {tb.TSR_operational:.3f}, Cp_max {tb.Cp.max:.4f}, gearbox ratio {tb.Ng:.4f}")
        return 0
    with tempfile.TemporaryDirectory() as d:
        tune(dest=Path(d))
        bad = [f for f in (TUNING_YAML, DISCON_IN, PERF_TXT)
               if _undated((Path(d) / f).read_text()) != _undated((ROSCO_DIR / f).read_text())]
        if write_physics_table(path=Path(d) / "t.csv").read_text() != PHYSICS_TABLE.read_text():
            bad.append(str(PHYSICS_TABLE))
    if bad:
        print("differs from the committed files: " + ", ".join(bad))
        return 1
    print("committed ROSCO files are up to date")
    return 0


if __name__ == "__main__":
    sys.exit(main())
