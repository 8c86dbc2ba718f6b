"""The SSP systems: the readable sources in ``ssp/`` (SystemStructure.ssd and .ssv files, committed) and
the packed archives ``build/<System>.ssp`` (zip: SystemStructure.ssd, the .ssv files, resources/*.fmu).

- ``GearStage``: the gear stage FMU alone, bound to ``reference.ssv`` (every row of parameters.csv).
- ``Drivetrain``: the reference turbine of ``ssp/Drivetrain/turbine.yaml`` (docs/turbine.md) closed THROUGH the
  gear stage: Wind (pyconturb IEC turbulence) -> Rotor (the turbine's Cp table, rotor inertia, compliant
  low-speed shaft, upstream stages, pitch actuator) <-> GearStage (the drivetrain variant
  HelicalGearStageDrivetrain: T_in in, its terminal angle and mean speed out at the input; n_out out, T_load in
  at the output; the generator rotor as its load.J) <-> Generator (torque lag, efficiency), and the Controller
  (NREL's ROSCO, DrivetrainController) reading the speeds, wind, pitch and torque and commanding the generator
  torque and the pitch.  Each extra component is its own small pythonfmu FMU (fmu_src/models/Drivetrain*).
- ``ssp/cases/*.ssv``: the paper's cases as parameter sets of the gear stage component.

Every component has exactly one ParameterBinding (an .ssv next to the .ssd, names = the FMU's variable
names, no prefix): that is the form both libcosim (which applies only a component's first set by default)
and the hgrbs runner apply.  fmpy's ``simulate_ssp`` applies no binding; its ``parameter_set`` argument
takes names prefixed with the component (``GearStage.solver.h``): each package also carries
``system.ssv``, the same values prefixed, referenced by no binding (``fmpy.ssp.ssd.read_ssv``).  Only
connected inputs are declared as connectors (fmpy sets every declared input from its connection each step,
and its resolver fails on an unconnected one).  No LinearTransformation: connected connectors carry the same
unit.

    python -m hgrbs_tools.systems.ssp --write-sources ssp     # regenerate the committed sources
    python build_fmu.py                                 # builds the FMUs, then calls build_systems()
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import zipfile
from pathlib import Path
from typing import NamedTuple

from hgrbs.ssv import SSC_NS, SSD_NS, SSV_NS  # noqa: F401  (the one place of the SSP namespaces)
from hgrbs_tools.build.fmus import MODELS

from hgrbs_tools.common.paths import ROOT
SSP_SOURCES = ROOT / "ssp"

FMU_TYPE = "application/x-fmu-sharedlibrary"
GEAR_STAGE_FMU = "HelicalGearStage.fmu"
DRIVETRAIN_STAGE_FMU = "HelicalGearStageDrivetrain.fmu"     # the stage in the drivetrain (torques in, speeds out)
SYSTEM_SSV = "system.ssv"       # every binding of the package, prefixed with the component (fmpy's parameter_set)
DRIVETRAIN_MODELS = {             # component name -> model identifier (fmu_src/models/<id>/)
    "Wind": "DrivetrainWind",
    "Rotor": "DrivetrainRotor",
    "Generator": "DrivetrainGenerator",
    "Controller": "DrivetrainController",
}
DRIVETRAIN_ORDER = ("Wind", "Rotor", "GearStage", "Generator", "Controller")    # the SSD's elements
DRIVETRAIN_EXPERIMENT = MODELS["DrivetrainRotor"]
DRIVETRAIN_WIND = 11.0            # m/s: the system's default mean wind (just below rated, 11.97 m/s)

# Drivetrain gear stage: RK4 at 5e-5 s (stable below 9.4e-5 s, MODEL.md) for speed in the system runs
DRIVETRAIN_GEARSTAGE = {"solver.h": (5e-5, "s", "Real",
                                     "RK4 step of the gear stage in the drivetrain (2.5x the reference 2e-5 s "
                                     "for speed; stable up to 9.4e-5 s)")}

CONNECTIONS = (   # (start element, start connector, end element, end connector)
    ("Wind", "v", "Rotor", "v"),
    ("Wind", "v", "Controller", "v"),
    ("Rotor", "T_in", "GearStage", "T_in"),
    ("GearStage", "phi_in", "Rotor", "phi_in"),                 # the angle coupling (shaft_coupling 1)
    ("GearStage", "omega_in_mean", "Rotor", "omega_in_mean"),
    ("GearStage", "n_out", "Generator", "n_gen"),
    ("Generator", "T_gen", "GearStage", "T_load"),
    ("GearStage", "n_out", "Controller", "n_gen"),
    ("Rotor", "n_rotor", "Controller", "n_rotor"),
    ("Rotor", "pitch", "Controller", "pitch"),
    ("Generator", "T_gen", "Controller", "T_gen"),
    ("Controller", "T_gen_demand", "Generator", "T_demand"),
    ("Controller", "pitch_demand", "Rotor", "pitch_demand"),
)

# the turbine cut across the rotor's inertia (issue 23): the rotor's inertia, the low-speed shaft and the upstream
# stages in the gear stage (rotor.inside = 1), so no stiff spring crosses an FMU boundary; the rotor hands the
# stage its aerodynamic torque and reads the rotor speed back (shaft_coupling 2)
ROTOR_CUT_CONNECTIONS = (
    ("Wind", "v", "Rotor", "v"),
    ("Wind", "v", "Controller", "v"),
    ("Rotor", "T_aero", "GearStage", "T_aero"),
    ("GearStage", "n_rotor", "Rotor", "n_rotor_in"),
    ("GearStage", "n_out", "Generator", "n_gen"),
    ("Generator", "T_gen", "GearStage", "T_load"),
    ("GearStage", "n_out", "Controller", "n_gen"),
    ("GearStage", "n_rotor", "Controller", "n_rotor"),
    ("Rotor", "pitch", "Controller", "pitch"),
    ("Generator", "T_gen", "Controller", "T_gen"),
    ("Controller", "T_gen_demand", "Generator", "T_demand"),
    ("Controller", "pitch_demand", "Rotor", "pitch_demand"),
)


class TurbineSystem(NamedTuple):
    """One way of closing the turbine through the stage: the package's name (ssp/<name>, build/<name>.ssp),
    its connections, the rotor's shaft_coupling, the communication step (the OMSimulator annotation's and the
    DefaultExperiment's: the step the runner, ``hgrbs dlc`` and the tests use for it) and what it says."""
    name: str
    connections: tuple
    shaft_coupling: int
    step: float
    description: str
    rotor_description: str
    multiples: tuple = ()           # (component, step multiple of ``step``): the stepping annotation
    hidden: tuple = ()              # (component, outputs): not offered as connectors (they read 0 here)


REFERENCE = TurbineSystem(
    "Drivetrain", CONNECTIONS, 1, 1e-3,
    "The hgrbs 1.5 MW reference turbine (ssp/Drivetrain/turbine.yaml) closed through the gear stage: pyconturb "
    "IEC turbulence, the rotor with its table, low-speed shaft and upstream stages, the helical gear stage "
    "(drivetrain variant), the generator, and NREL's ROSCO controller",
    "Rotor with the turbine's Cp table, compliant low-speed shaft, upstream stages, pitch actuator "
    "(DrivetrainRotor FMU)")
ROTOR_CUT = TurbineSystem(
    "DrivetrainRotorCut", ROTOR_CUT_CONNECTIONS, 2, 1e-2,
    "The hgrbs 1.5 MW reference turbine (ssp/Drivetrain/turbine.yaml) cut across the rotor's inertia: the "
    "rotor's inertia, the low-speed shaft and the upstream stages inside the gear stage (rotor.inside = 1), the "
    "rotor's aerodynamics and pitch actuator, the generator and NREL's ROSCO around it, at a 10 ms "
    "communication step (docs/ssp.md: the same loads as Drivetrain.ssp at 1 ms)",
    "Rotor aerodynamics (the turbine's Cp table) and pitch actuator; the stage holds its inertia and shaft "
    "(shaft_coupling 2, DrivetrainRotor FMU)",
    # every part at the 10 ms step (ROSCO samples at 10 ms, the wind is a 50 ms series), so every host runs it
    # alike; no step multiples (the runner's SSPRunner.run(multiples=...) steps the stage at 2 ms beside the
    # others' 10 ms for its outputs every 2 ms: the same trajectory, the stage's inputs change every 10 ms)
    (),
    # the rotor's shaft outputs read 0 with the shaft in the stage: the stage's lss.T, energy.rotor_side_loss
    # and energy.rotor_side are them
    (("Rotor", ("T_in", "T_shaft", "P_loss", "P_damp", "E_shaft")),))
SYSTEMS = (REFERENCE, ROTOR_CUT)


# the paper's cases (Sec. 3): speed, eccentricity of both gears, bearing clearance, both clearance models
CASE_SPEEDS = (500, 700)                 # r/min
CASE_ECCENTRICITIES = (50, 100)          # um
CASE_CLEARANCES = (0, 30, 60, 100)       # um
CASE_MODELS = (0, 1)


# ---- component interfaces ----------------------------------------------------------------------------
def gear_stage_connectors():
    """(name, kind, unit) of the gear stage FMU's outputs (GearStage.ssp connects nothing: its inputs are
    bound by the parameter set, not declared as connectors)."""
    from hgrbs.dofs import OUTPUT_NAMES, OUTPUT_UNITS
    return [(n, "output", OUTPUT_UNITS[n]) for n in OUTPUT_NAMES]


def drivetrain_stage_connectors(system: TurbineSystem = REFERENCE):
    """(name, kind, unit) of the drivetrain variant's connected inputs and its outputs (hgrbs.dofs)."""
    from hgrbs.dofs import DRIVETRAIN_OUTPUTS
    units = {"T_in": "N.m", "T_load": "N.m", "T_aero": "N.m"}
    connected = [bc for _, _, b, bc in system.connections if b == "GearStage"]
    return [(n, "input", units[n]) for n in connected] + [(o[0], "output", o[1]) for o in DRIVETRAIN_OUTPUTS]


def _model_connectors(model_id: str, component: str, system: TurbineSystem = REFERENCE):
    """(name, kind, unit) of a drivetrain part's connected inputs and all its outputs, from its VARIABLES table
    (fmpy sets every declared input from its connection each step, so only connected inputs are declared)."""
    from hgrbs_tools.build.fmus import load_variables, model_script
    connected = {bc for _, _, b, bc in system.connections if b == component}
    hidden = {n for c, names in system.hidden if c == component for n in names}
    out = [(v.name, v.causality, v.unit or "1") for v in load_variables(model_script(model_id))
           if (v.causality == "input" and v.name in connected) or (v.causality == "output" and v.name not in hidden)]
    missing = connected - {n for n, k, _ in out if k == "input"}
    if missing:
        raise ValueError(f"{model_id}: connected inputs {sorted(missing)} are not among its inputs")
    return out


def drivetrain_tables(system: TurbineSystem = REFERENCE):
    """Component name -> (connectors [(name, kind, unit)], ParamSpec table or None) of the drivetrain parts."""
    from hgrbs import turbine as tb
    tables = {"Wind": tb.WIND_PARAMS, "Rotor": tb.ROTOR_PARAMS, "Generator": tb.GENERATOR_PARAMS,
              "Controller": None}
    return {c: (_model_connectors(m, c, system), tables[c]) for c, m in DRIVETRAIN_MODELS.items()}


def turbine_case_values(v_mean: float = DRIVETRAIN_WIND, seed: int = 1, i_ref: float | None = None,
                        gust_V: float = 0.0, gust_t0: float = 5.0, T_turb: float = 660.0, t: dict | None = None,
                        field: int | None = None):
    """Every system-level value (``Component.variable`` -> (value, unit, kind)) of a run of the turbine at the
    mean wind ``v_mean``: the wind (turbulence seed, the class's i_ref unless given, the extreme operating
    gust), and a start near the steady state at v_mean (hgrbs_tools.turbine.definition.steady_start: the rotor at the
    table's optimal tip-speed ratio below rated speed, else rated speed at the pitch that gives rated power),
    the gear stage's n_0 and the generator's filter matched to it (n_0 must be n_rotor0 * ratio_up), and the
    generator's torque at the start, the table's aerodynamic torque there through the gearbox (eta_up / G:
    ROSCO's first sample measures it, so the run starts without a torque step).  The
    design load cases (``hgrbs dlc``) write these into an .ssv next to the system.  ``field``: the Wind's
    (0 the hub point, 1 the rotor-effective wind); none given, the FMU's default (1)."""
    from hgrbs_tools.turbine import definition as tu
    t = t or tu.read_turbine()
    n0, b0 = tu.steady_start(float(v_mean), t)
    n0, b0 = round(n0, 6), round(b0, 6)
    G = tu.gearbox_ratio(t)
    rp, stage, _ = tu.turbine_parts(t)
    from hgrbs import turbine as tb
    T_a, _, _ = tb.Rotor({**rp, "n_rotor0": n0, "pitch0": b0}, stage).aero_torque(n0 * tb.RPM, float(v_mean), b0)
    T_gen0 = round(T_a * t["eta_up"] / G, 3)           # the air-gap torque that holds the start speed at v_mean
    vals = {
        "Wind.v_mean": (float(v_mean), "m/s", "Real"),
        "Wind.i_ref": (float(t["i_ref"] if i_ref is None else i_ref), "1", "Real"),
        "Wind.z_hub": (float(t["hub_height"]), "m", "Real"),
        "Wind.R_disc": (float(t["rotor_radius"]), "m", "Real"),
        "Wind.shear": (float(t["wind_shear"]), "1", "Real"),
        "Wind.seed": (int(seed), "1", "Integer"),
        "Wind.T_turb": (float(T_turb), "s", "Real"),
        "Wind.gust_V": (float(gust_V), "m/s", "Real"),
        "Wind.gust_t0": (float(gust_t0), "s", "Real"),
        "Rotor.n_rotor0": (n0, "rpm", "Real"),
        "Rotor.pitch0": (b0, "rad", "Real"),
        "GearStage.n_0": (round(n0 * t["ratio_up"], 9), "rpm", "Real"),
        "Generator.n_gen0": (round(n0 * G, 9), "rpm", "Real"),
        "Generator.T_gen0": (T_gen0, "N.m", "Real"),
    }
    if field is not None:
        vals["Wind.field"] = (int(field), "1", "Integer")
    return vals


def drivetrain_values(system: TurbineSystem = REFERENCE):
    """The turbine's parameter values per component (name -> (value, unit, kind, description)): the parts of
    turbine.yaml (hgrbs_tools.turbine.definition.turbine_parts), the default case's wind and start
    (:func:`turbine_case_values` at DRIVETRAIN_WIND), over the defaults of hgrbs.turbine's tables."""
    from hgrbs_tools.turbine import definition as tu
    from hgrbs.params import SPEC
    t = tu.read_turbine()
    rp, stage, gp = tu.turbine_parts(t)
    tables = drivetrain_tables(system)
    case = turbine_case_values(DRIVETRAIN_WIND, t=t)
    src = "turbine.yaml"
    over = {
        "Wind": {},
        "Rotor": {**rp, "shaft_coupling": system.shaft_coupling},
        "Generator": dict(gp),
    }
    why = {
        ("Rotor", "R"): f"{src} rotor_radius", ("Rotor", "rho_air"): f"{src} rho_air",
        ("Rotor", "J_rotor"): f"{src} rotor_inertia (hub and blades)",
        ("Rotor", "k_shaft"): f"{src} lss_stiffness (WindPACT DTTorSpr)",
        ("Rotor", "c_shaft"): f"{src} lss_damping (WindPACT DTTorDmp)",
        ("Rotor", "ratio_up"): f"{src} ratio_up (rated rotor speed x ratio_up = 500 r/min at the stage)",
        ("Rotor", "eta_up"): f"{src} eta_up", ("Rotor", "cp_model"): "the turbine's table (NREL 2.8-127 at R)",
        ("Rotor", "pitch_source"): "ROSCO's pitch demand (the Controller)",
        ("Rotor", "pitch_rate"): f"{src} max_pitch_rate", ("Rotor", "pitch_max"): "ROSCO's PC_MaxPit (1.57 rad)",
        ("Rotor", "pitch_tau"): "the pitch actuator's time constant (ROSCO assumes an ideal actuator)",
        ("Rotor", "shaft_coupling"): ("the angle coupling: energy-consistent at the stage's input (docs/coupling.md)"
                                      if system.shaft_coupling == 1 else
                                      "the stage holds the rotor's inertia and shaft (its rotor.inside = 1)"),
        ("Generator", "torque_source"): "ROSCO's torque demand (the Controller)",
        ("Generator", "tau_T"): f"{src} generator_torque_lag", ("Generator", "eta_gen"): f"{src} generator_efficiency",
        ("Generator", "P_rated"): f"{src} rated_power",
    }
    for k, (v, _u, _kind) in case.items():
        comp, _, name = k.partition(".")
        if comp in over:
            over[comp][name] = v
    vals = {}
    for comp in ("Wind", "Rotor", "Generator"):
        table = tables[comp][1]
        vals[comp] = {}
        for p in table:
            v = over[comp].get(p.name, p.default)
            d = p.description
            if (comp, p.name) in why:          # the table's generic text, then where this value comes from
                d = f"{d.split(' (')[0]}: {why[(comp, p.name)]}"
            elif f"{comp}.{p.name}" in case:
                d = f"{d.split(' (')[0]}: the default case (systems.turbine_case_values at {DRIVETRAIN_WIND:g} m/s)"
            vals[comp][p.name] = (v, p.unit, p.kind, d)
    vals["GearStage"] = dict(DRIVETRAIN_GEARSTAGE)
    vals["GearStage"]["n_0"] = (case["GearStage.n_0"][0], "rpm", "Real",
                                "Input terminal speed at the start: n_rotor0 * ratio_up of rotor.ssv")
    vals["GearStage"]["load.J"] = (float(t["generator_inertia"]), SPEC["load.J"].unit, "Real",
                                   "The generator rotor on the stage's output shaft (turbine.yaml generator_inertia)")
    if system.shaft_coupling == 2:              # the rotor side inside the stage: turbine.yaml's rotor and shaft
        from hgrbs.variant import SPEC as VSPEC
        for name, key, what in (("rotor.J", "rotor_inertia", "rotor_inertia (hub and blades)"),
                                ("lss.k", "lss_stiffness", "lss_stiffness (WindPACT DTTorSpr)"),
                                ("lss.c", "lss_damping", "lss_damping (WindPACT DTTorDmp)"),
                                ("upstream.ratio", "ratio_up", "ratio_up"), ("upstream.eta", "eta_up", "eta_up")):
            vals["GearStage"][name] = (float(t[key]), VSPEC[name].unit, "Real",
                                       f"{VSPEC[name].description.split(' (')[0]}: {src} {what}")
        vals["GearStage"]["rotor.inside"] = (1, "1", "Integer",
                                             "The rotor's inertia, the low-speed shaft and the upstream stages are "
                                             "in the stage: the cut across the rotor's inertia")
    vals["Controller"] = {
        "DT": (float(t["controller"]["DT"]), "s", "Real", "ROSCO's sample time (turbine.yaml controller DT)"),
        "gen_eff": (float(t["generator_efficiency"]), "1", "Real",
                    "Generator efficiency ROSCO's measured power uses (turbine.yaml generator_efficiency)"),
    }
    return vals


# ---- XML writers ---------------------------------------------------------------------------------------
def _ssd_root(name: str, description: str):
    from lxml import etree
    return etree.Element(f"{{{SSD_NS}}}SystemStructureDescription",
                         nsmap={"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS},
                         version="1.0", name=name, description=description,
                         generationTool="hgrbs_tools.systems.ssp")


def _component(elements, name: str, source: str, connectors, binding: str, description: str):
    from lxml import etree
    c = etree.SubElement(elements, f"{{{SSD_NS}}}Component", name=name, type=FMU_TYPE, source=source,
                         description=description)
    cs = etree.SubElement(c, f"{{{SSD_NS}}}Connectors")
    for cname, kind, unit in connectors:
        ce = etree.SubElement(cs, f"{{{SSD_NS}}}Connector", name=cname, kind=kind)
        etree.SubElement(ce, f"{{{SSC_NS}}}Real", unit=unit)
    pb = etree.SubElement(c, f"{{{SSD_NS}}}ParameterBindings")
    etree.SubElement(pb, f"{{{SSD_NS}}}ParameterBinding", source=binding)
    return c


def _finish_ssd(root, units, experiment):
    from lxml import etree

    from hgrbs.units import base_attributes
    us = etree.SubElement(root, f"{{{SSD_NS}}}Units")
    for u in units:
        attrs = base_attributes(u)
        if attrs is None:
            continue
        ue = etree.SubElement(us, f"{{{SSC_NS}}}Unit", name=u)
        etree.SubElement(ue, f"{{{SSC_NS}}}BaseUnit", **attrs)
    etree.SubElement(root, f"{{{SSD_NS}}}DefaultExperiment", startTime=repr(experiment["startTime"]),
                     stopTime=repr(experiment["stopTime"]))


OMS_NS = "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"


def _oms_annotation(system, step: float):
    """OMSimulator types a system only by its own vendor annotation (a plain SSP 1.0 system is refused):
    a fixed-step co-simulation master at the system's communication step.  fmpy and libcosim skip it."""
    from lxml import etree
    ann = etree.SubElement(system, f"{{{SSD_NS}}}Annotations")
    a = etree.SubElement(ann, f"{{{SSC_NS}}}Annotation", type="org.openmodelica")
    oms = etree.SubElement(a, f"{{{OMS_NS}}}Annotations", nsmap={"oms": OMS_NS})
    info = etree.SubElement(oms, f"{{{OMS_NS}}}SimulationInformation")
    etree.SubElement(info, f"{{{OMS_NS}}}FixedStepMaster", description="oms-ma", stepSize=repr(float(step)),
                     absoluteTolerance="0.0001", relativeTolerance="0.0001")


def _stepping_annotation(system, ts: TurbineSystem):
    """The project's runner's stepping (hgrbs_tools.hosts.ssp_runner.STEPPING_TYPE): the base step and each
    component's step multiple; other hosts skip it."""
    if not ts.multiples:
        return
    from lxml import etree

    from hgrbs_tools.hosts.ssp_runner import STEPPING_NS, STEPPING_TYPE
    ann = system.find(f"{{{SSD_NS}}}Annotations")
    a = etree.SubElement(ann, f"{{{SSC_NS}}}Annotation", type=STEPPING_TYPE)
    st = etree.SubElement(a, f"{{{STEPPING_NS}}}Stepping", nsmap={"hs": STEPPING_NS}, baseStep=repr(ts.step))
    for name, m in ts.multiples:
        etree.SubElement(st, f"{{{STEPPING_NS}}}Component", name=name, stepMultiple=str(m))


def _write_xml(root, path: Path):
    from lxml import etree
    path.parent.mkdir(parents=True, exist_ok=True)
    etree.ElementTree(root).write(str(path), xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return path


def _units_of(connectors):
    out = []
    for _, _, u in connectors:
        if u not in out:
            out.append(u)
    return out


def write_system_ssv(path: Path, bindings: dict) -> Path:
    """``system.ssv``: every binding of a package, named ``Component.variable`` (fmpy's ``parameter_set``;
    referenced by no ParameterBinding, so libcosim and the hgrbs runner leave it alone)."""
    from hgrbs.ssv import write_ssv
    vals, desc = {}, {}
    for comp, rows in bindings.items():
        for n, row in rows.items():
            vals[f"{comp}.{n}"] = row[:3]
            if len(row) > 3 and row[3]:
                desc[f"{comp}.{n}"] = row[3]
    return write_ssv(path, vals, name="system", descriptions=desc)


def write_gear_stage_sources(dest: Path) -> list[Path]:
    from lxml import etree

    from hgrbs.params import Parameters, SPEC, NAMES
    from hgrbs.ssv import write_ssv
    dest = Path(dest)
    root = _ssd_root("GearStage", "The 22-DOF helical gear stage alone, bound to the reference parameters")
    system = etree.SubElement(root, f"{{{SSD_NS}}}System", name="GearStage")
    elements = etree.SubElement(system, f"{{{SSD_NS}}}Elements")
    cons = gear_stage_connectors()
    _component(elements, "GearStage", f"resources/{GEAR_STAGE_FMU}", cons, "reference.ssv",
               "HelicalGearStage FMU (hgrbs)")
    experiment = MODELS["HelicalGearStage"]
    _oms_annotation(system, experiment["stepSize"])
    _finish_ssd(root, _units_of(cons), experiment)
    p = Parameters()
    rows = {n: (p[n], SPEC[n].unit, SPEC[n].kind, SPEC[n].description) for n in NAMES}
    ssv = write_ssv(dest / "reference.ssv", {n: r[:3] for n, r in rows.items()},
                    name="reference", descriptions={n: r[3] for n, r in rows.items()})
    return [_write_xml(root, dest / "SystemStructure.ssd"), ssv,
            write_system_ssv(dest / SYSTEM_SSV, {"GearStage": rows})]


def write_drivetrain_sources(dest: Path, turbine_system: TurbineSystem = REFERENCE) -> list[Path]:
    from lxml import etree

    from hgrbs.ssv import write_ssv
    dest = Path(dest)
    ts = turbine_system
    tables = drivetrain_tables(ts)
    values = drivetrain_values(ts)
    root = _ssd_root(ts.name, ts.description)
    system = etree.SubElement(root, f"{{{SSD_NS}}}System", name=ts.name)
    elements = etree.SubElement(system, f"{{{SSD_NS}}}Elements")
    descriptions = {
        "Wind": "Wind at the rotor: IEC 61400-1 Kaimal turbulence by pyconturb as the rotor-effective wind (the "
                "disc average of a 24-point field; field 0: the hub point), the extreme operating gust "
                "(DrivetrainWind FMU)",
        "Rotor": ts.rotor_description,
        "GearStage": "HelicalGearStageDrivetrain FMU (hgrbs): the stage as a torsional member of the drivetrain, "
                     "reference parameters, the generator rotor as its load.J" +
                     ("; the rotor's inertia, the low-speed shaft and the upstream stages inside (rotor.inside = 1)"
                      if ts.shaft_coupling == 2 else ""),
        "Generator": "Generator: air-gap torque lagged behind ROSCO's demand, efficiency (DrivetrainGenerator FMU)",
        "Controller": "NREL ROSCO tuned for the turbine by rosco.toolbox (DrivetrainController FMU)",
    }
    units = []
    for comp in DRIVETRAIN_ORDER:
        if comp == "GearStage":
            cons, src = drivetrain_stage_connectors(ts), f"resources/{DRIVETRAIN_STAGE_FMU}"
        else:
            cons, src = tables[comp][0], f"resources/{DRIVETRAIN_MODELS[comp]}.fmu"
        _component(elements, comp, src, cons, f"{comp.lower()}.ssv", descriptions[comp])
        units += cons
    conns = etree.SubElement(system, f"{{{SSD_NS}}}Connections")
    for a, ac, b, bc in ts.connections:
        etree.SubElement(conns, f"{{{SSD_NS}}}Connection", startElement=a, startConnector=ac,
                         endElement=b, endConnector=bc)
    _oms_annotation(system, ts.step)
    _stepping_annotation(system, ts)
    _finish_ssd(root, _units_of(units), DRIVETRAIN_EXPERIMENT)
    out = [_write_xml(root, dest / "SystemStructure.ssd")]
    for comp in DRIVETRAIN_ORDER:
        rows = values[comp]
        out.append(write_ssv(dest / f"{comp.lower()}.ssv", {k: v[:3] for k, v in rows.items()}, name=comp.lower(),
                             descriptions={k: v[3] for k, v in rows.items()}))
    sys_vals = {c: dict(values[c]) for c in DRIVETRAIN_ORDER}
    # a host that propagates no initial value (fmpy's simulate_ssp) calls ROSCO's start with the controller's
    # start values: system.ssv (fmpy's parameter_set) gives it the turbine's start as its first measurements
    start = {"n_gen": ("Generator", "n_gen0", "rpm"), "n_rotor": ("Rotor", "n_rotor0", "rpm"),
             "v": ("Wind", "v_mean", "m/s"), "pitch": ("Rotor", "pitch0", "rad"),
             "T_gen": ("Generator", "T_gen0", "N.m")}
    for name, (comp, src, unit) in start.items():
        sys_vals["Controller"][name] = (values[comp][src][0], unit, "Real",
                                        f"ROSCO's first measurement for hosts that propagate no initial value "
                                        f"(fmpy's simulate_ssp): {comp}.{src}")
    # and the gear stage its first torques (its static start is solved at them): the generator's T_gen0 at
    # the output, the same torque through the stage's ratio at the input (the rotor's at the start wind)
    from hgrbs import Parameters
    T0 = values["Generator"]["T_gen0"][0]
    first = [("T_in", T0 * Parameters().ratio), ("T_load", T0)]
    if ts.shaft_coupling == 2:          # the rotor side inside: its start is at rest under the first T_aero
        g = values["GearStage"]
        first = [("T_aero", T0 * Parameters().ratio * g["upstream.ratio"][0] / g["upstream.eta"][0]),
                 ("T_load", T0)]
    for name, val in first:
        sys_vals["GearStage"][name] = (round(val, 6), "N.m", "Real",
                                       "the stage's first torque for hosts that propagate no initial value "
                                       "(fmpy's simulate_ssp): Generator.T_gen0 through the stage")
    out.append(write_system_ssv(dest / SYSTEM_SSV, sys_vals))
    return out


def case_name(n: int, e_um: int, c_um: int, model: int) -> str:
    return f"n{n}_e{e_um}_c{c_um}_m{model}"


def write_cases(dest: Path) -> list[Path]:
    from hgrbs.params import SPEC
    from hgrbs.ssv import write_ssv
    dest = Path(dest)
    out = []
    for n in CASE_SPEEDS:
        for e in CASE_ECCENTRICITIES:
            for c in CASE_CLEARANCES:
                for m in CASE_MODELS:
                    vals = {"n_in": float(n), "rho_1": e / 1e6, "rho_2": e / 1e6}
                    vals.update({f"bearing{j}.gamma_0": c / 1e6 for j in range(1, 5)})
                    vals["clearance_model"] = m
                    desc = {"n_in": f"{n} r/min", "rho_1": f"{e} um", "rho_2": f"{e} um",
                            **{f"bearing{j}.gamma_0": f"{c} um" for j in range(1, 5)},
                            "clearance_model": ("0: radial gap (physical)" if m == 0
                                                else "1: as printed in Eqs. 14-16")}
                    name = case_name(n, e, c, m)
                    out.append(write_ssv(dest / f"{name}.ssv", {k: (v, SPEC[k].unit, SPEC[k].kind)
                                                                for k, v in vals.items()},
                                         name=name, descriptions=desc))
    return out


def write_sources(root: Path = SSP_SOURCES) -> list[Path]:
    """(Re)write every file of ``ssp/``; returns the paths."""
    root = Path(root)
    return (write_gear_stage_sources(root / "GearStage")
            + [p for ts in SYSTEMS for p in write_drivetrain_sources(root / ts.name, ts)]
            + write_cases(root / "cases"))


# ---- archives -----------------------------------------------------------------------------------------
def pack(system_dir: Path, fmus: list[Path], dest: Path) -> Path:
    """Zip the system folder's .ssd/.ssv files and ``fmus`` (as resources/<name>) into ``dest``."""
    system_dir, dest = Path(system_dir), Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(dest.name + ".part")
    with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(system_dir / "SystemStructure.ssd", "SystemStructure.ssd")
        for f in sorted(system_dir.glob("*.ssv")):
            z.write(f, f.name)
        for f in fmus:
            z.write(f, f"resources/{Path(f).name}")
    part.replace(dest)
    return dest


def build_systems(build_dir: Path, fmus: dict[str, Path], sources: Path = SSP_SOURCES) -> list[Path]:
    """Pack ``build/GearStage.ssp`` and ``build/Drivetrain.ssp`` from the committed ``ssp/`` sources and the
    built FMUs (model identifier -> path).  Packing reads the committed files only, so the build needs neither
    rosco.toolbox nor the turbine's steady-state solve; that the sources equal what the parameters and
    turbine.yaml produce is ``check_sources``' (run by tests/test_ssp.py; ``--write-sources`` regenerates)."""
    build_dir = Path(build_dir)
    gs = Path(fmus["HelicalGearStage"])
    dt = [Path(fmus["HelicalGearStageDrivetrain"] if c == "GearStage" else fmus[DRIVETRAIN_MODELS[c]])
          for c in DRIVETRAIN_ORDER]
    return [pack(Path(sources) / "GearStage", [gs], build_dir / "GearStage.ssp"),
            *(pack(Path(sources) / ts.name, dt, build_dir / f"{ts.name}.ssp") for ts in SYSTEMS)]


def check_sources(sources: Path = SSP_SOURCES) -> list[str]:
    """Names of the files of ``sources`` that differ from (or are missing against) a fresh generation."""
    sources = Path(sources)
    with tempfile.TemporaryDirectory() as tmp:
        fresh = write_sources(Path(tmp))
        bad = []
        for f in fresh:
            rel = f.relative_to(tmp)
            have = sources / rel
            if not have.exists() or have.read_bytes() != f.read_bytes():
                bad.append(str(rel))
        return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Write the SSP sources (ssp/) or check them")
    ap.add_argument("--write-sources", type=Path, metavar="DIR", help="write the sources into DIR (e.g. ssp)")
    ap.add_argument("--check", type=Path, metavar="DIR", help="list files of DIR that are out of date")
    args = ap.parse_args(argv)
    if args.write_sources:
        for p in write_sources(args.write_sources):
            print(p)
    if args.check:
        bad = check_sources(args.check)
        for b in bad:
            print(f"out of date: {b}")
        return 1 if bad else 0
    return 0


if __name__ == "__main__":
    sys.exit(main())
