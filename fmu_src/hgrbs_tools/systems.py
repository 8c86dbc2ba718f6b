"""The SSP systems: the readable sources in ``ssp/`` (SystemStructure.ssd and .ssv files, committed) and
the packed archives ``build/<System>.ssp`` (zip: SystemStructure.ssd, the .ssv files, resources/*.fmu).

- ``GearStage``: the gear stage FMU alone, bound to ``reference.ssv`` (every row of parameters.csv).
- ``Drivetrain``: the closed loop of a 1.5 MW turbine THROUGH the gear stage (hgrbs.drivetrain): Wind -> Rotor
  (rotor inertia, compliant low-speed shaft, upstream stages, pitch) <-> GearStage (the drivetrain variant
  HelicalGearStageDrivetrain: T_in in, n_in out at the input; n_out out, T_load in at the output) <->
  Generator; each extra component is its own small pythonfmu FMU (DrivetrainWind/Rotor/Generator).
- ``ssp/cases/*.ssv``: the paper's cases as parameter sets of the gear stage component.

Every component has exactly one ParameterBinding (an .ssv next to the .ssd, names = the FMU's variable
names, no prefix): that is the form both libcosim (which applies only a component's first set by default)
and the hgrbs runner apply.  fmpy's ``simulate_ssp`` applies no binding; its ``parameter_set`` argument
takes names prefixed with the component (``GearStage.solver.h``): each package also carries
``system.ssv``, the same values prefixed, referenced by no binding (``fmpy.ssp.ssd.read_ssv``).  Only
connected inputs are declared as connectors (fmpy sets every declared input from its connection each step,
and its resolver fails on an unconnected one).  No LinearTransformation: connected connectors carry the same
unit.

    python -m hgrbs_tools.systems --write-sources ssp     # regenerate the committed sources
    python build_fmu.py                                 # builds the FMUs, then calls build_systems()
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import zipfile
from pathlib import Path

from hgrbs.ssv import SSC_NS, SSD_NS, SSV_NS  # noqa: F401  (the one place of the SSP namespaces)
from hgrbs_tools.build import MODELS

SRC = Path(__file__).resolve().parent.parent          # fmu_src/
ROOT = SRC.parent
SSP_SOURCES = ROOT / "ssp"

FMU_TYPE = "application/x-fmu-sharedlibrary"
GEAR_STAGE_FMU = "HelicalGearStage.fmu"
DRIVETRAIN_STAGE_FMU = "HelicalGearStageDrivetrain.fmu"     # the stage in the drivetrain (torques in, speeds out)
SYSTEM_SSV = "system.ssv"       # every binding of the package, prefixed with the component (fmpy's parameter_set)
DRIVETRAIN_MODELS = {             # component name -> model identifier (fmu_src/models/<id>/)
    "Wind": "DrivetrainWind",
    "Rotor": "DrivetrainRotor",
    "Generator": "DrivetrainGenerator",
}
DRIVETRAIN_EXPERIMENT = MODELS["DrivetrainRotor"]

# Drivetrain gear stage: RK4 at 5e-5 s (stable below 9.4e-5 s, MODEL.md) for speed in the system runs
DRIVETRAIN_GEARSTAGE = {"solver.h": (5e-5, "s", "Real",
                                     "RK4 step of the gear stage in the drivetrain (2.5x the reference 2e-5 s "
                                     "for speed; stable up to 9.4e-5 s)")}

CONNECTIONS = (   # (start element, start connector, end element, end connector)
    ("Wind", "v", "Rotor", "v"),
    ("GearStage", "n_in", "Rotor", "n_in"),
    ("Rotor", "T_in", "GearStage", "T_in"),
    ("GearStage", "n_out", "Generator", "n_gen"),
    ("Generator", "T_gen", "GearStage", "T_load"),
)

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


def drivetrain_stage_connectors():
    """(name, kind, unit) of the drivetrain variant's connected inputs and its outputs (hgrbs.dofs)."""
    from hgrbs.dofs import DRIVETRAIN_OUTPUTS
    from hgrbs.params import SPEC
    return [("T_in", "input", SPEC["T_in"].unit), ("T_load", "input", "N.m")] + \
           [(o[0], "output", o[1]) for o in DRIVETRAIN_OUTPUTS]


def drivetrain_tables():
    """Component name -> (connectors [(name, kind, unit)], DTParam table) of the drivetrain slaves."""
    from hgrbs import drivetrain as dt
    return {
        "Wind": ([("v", "output", "m/s")], dt.WIND_PARAMS),
        "Rotor": ([("v", "input", "m/s"), ("n_in", "input", "rpm")]
                  + [(n, "output", dt.Rotor.OUTPUT_UNITS[n]) for n in dt.Rotor.OUTPUTS], dt.ROTOR_PARAMS),
        "Generator": ([("n_gen", "input", "rpm")]
                      + [(n, "output", dt.Generator.OUTPUT_UNITS[n]) for n in dt.Generator.OUTPUTS],
                      dt.GENERATOR_PARAMS),
    }


def drivetrain_stage_values(values=None):
    """The gear stage's bindings in the drivetrain: its RK4 step, and n_0 = the rotor's start speed through
    the upstream ratio (name -> (value, unit, kind, description))."""
    values = values or drivetrain_values()
    r = values["Rotor"]
    out = dict(DRIVETRAIN_GEARSTAGE)
    out["n_0"] = (r["n_rotor0"] * r["ratio_up"], "rpm", "Real",
                  "Input terminal speed at the start: n_rotor0 * ratio_up of rotor.ssv")
    return out


def drivetrain_values():
    """The drivetrain's parameter values per component: the defaults of hgrbs.drivetrain, with the
    generator's k_opt computed from the rotor and its filter starting at the rotor's initial speed."""
    from hgrbs import drivetrain as dt
    tables = drivetrain_tables()
    vals = {c: {p.name: p.default for p in tables[c][1]} for c in tables}
    # near rated wind with a gust in the 20 s default run; the rotor starts at lambda_opt of the mean wind
    vals["Wind"].update({"v_mean": 11.0, "gust_V": 3.0, "gust_t0": 5.0})
    lam, _ = dt.optimal_tsr()
    rotor = vals["Rotor"]
    rotor["n_rotor0"] = round(lam * vals["Wind"]["v_mean"] / rotor["R"] / dt.RPM, 3)
    vals["Generator"]["k_opt"] = round(dt.k_optimal(rotor), 6)
    vals["Generator"]["n_gen0"] = rotor["n_rotor0"] * rotor["ratio_up"] * dt.stage_ratio()
    return vals


# ---- XML writers ---------------------------------------------------------------------------------------
def _ssd_root(name: str, description: str):
    from lxml import etree
    return etree.Element(f"{{{SSD_NS}}}SystemStructureDescription",
                         nsmap={"ssd": SSD_NS, "ssc": SSC_NS, "ssv": SSV_NS},
                         version="1.0", name=name, description=description,
                         generationTool="hgrbs_tools.systems")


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


def write_drivetrain_sources(dest: Path) -> list[Path]:
    from lxml import etree

    from hgrbs.ssv import write_ssv
    dest = Path(dest)
    tables = drivetrain_tables()
    values = drivetrain_values()
    root = _ssd_root("Drivetrain", "1.5 MW wind-turbine drivetrain closed through the gear stage: wind, rotor with "
                     "the low-speed shaft, upstream stages and pitch control, the helical gear stage (drivetrain "
                     "variant: torques in, speeds out), generator with its torque controller")
    system = etree.SubElement(root, f"{{{SSD_NS}}}System", name="Drivetrain")
    elements = etree.SubElement(system, f"{{{SSD_NS}}}Elements")
    units, out = [], []
    descriptions = {"Wind": "Wind source (DrivetrainWind FMU)",
                    "Rotor": "Rotor, compliant low-speed shaft, upstream stages, pitch control (DrivetrainRotor FMU)",
                    "Generator": "Generator torque controller (DrivetrainGenerator FMU; its rotor inertia is the "
                                 "gear stage's load.J)"}
    for comp in ("Wind", "Rotor"):
        cons, table = tables[comp]
        _component(elements, comp, f"resources/{DRIVETRAIN_MODELS[comp]}.fmu", cons,
                   f"{comp.lower()}.ssv", descriptions[comp])
        units += cons
    gcons = drivetrain_stage_connectors()
    _component(elements, "GearStage", f"resources/{DRIVETRAIN_STAGE_FMU}", gcons, "gearstage.ssv",
               "HelicalGearStageDrivetrain FMU (hgrbs): the stage as a torsional member of the drivetrain, "
               "reference parameters")
    units += gcons
    cons, table = tables["Generator"]
    _component(elements, "Generator", f"resources/{DRIVETRAIN_MODELS['Generator']}.fmu", cons,
               "generator.ssv", descriptions["Generator"])
    units += cons
    conns = etree.SubElement(system, f"{{{SSD_NS}}}Connections")
    for a, ac, b, bc in CONNECTIONS:
        etree.SubElement(conns, f"{{{SSD_NS}}}Connection", startElement=a, startConnector=ac,
                         endElement=b, endConnector=bc)
    _oms_annotation(system, DRIVETRAIN_EXPERIMENT["stepSize"])
    _finish_ssd(root, _units_of(units), DRIVETRAIN_EXPERIMENT)
    out.append(_write_xml(root, dest / "SystemStructure.ssd"))
    bindings = {}
    for comp in ("Wind", "Rotor", "Generator"):
        table = tables[comp][1]
        desc = {p.name: p.description for p in table}
        if comp == "Generator":
            desc["k_opt"] = ("Torque constant of the k*omega^2 law, computed from the rotor of rotor.ssv "
                             "(hgrbs.drivetrain.k_optimal): eta_up 0.5 rho pi R^5 Cp_max / (lambda_opt^3 G^3)")
            desc["n_gen0"] = "Initial filtered speed: n_rotor0 * ratio_up of rotor.ssv times the gear stage's z1/z2"
        bindings[comp] = {p.name: (values[comp][p.name], p.unit, p.kind, desc[p.name]) for p in table}
    bindings["GearStage"] = drivetrain_stage_values(values)
    for comp in ("Wind", "Rotor", "Generator", "GearStage"):
        rows = bindings[comp]
        out.append(write_ssv(dest / f"{comp.lower()}.ssv", {k: v[:3] for k, v in rows.items()}, name=comp.lower(),
                             descriptions={k: v[3] for k, v in rows.items()}))
    out.append(write_system_ssv(dest / SYSTEM_SSV, {c: bindings[c] for c in ("Wind", "Rotor", "GearStage",
                                                                          "Generator")}))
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
    return (write_gear_stage_sources(root / "GearStage") + write_drivetrain_sources(root / "Drivetrain")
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
    """Pack ``build/GearStage.ssp`` and ``build/Drivetrain.ssp`` from the committed ``ssp/`` sources (checked
    against what the parameters produce first) and the built FMUs (model identifier -> path)."""
    build_dir = Path(build_dir)
    stale = check_sources(sources)
    if stale:
        raise RuntimeError(f"ssp/ sources are out of date with the parameters ({', '.join(stale)}): run "
                           "python -m hgrbs_tools.systems --write-sources ssp")
    gs = Path(fmus["HelicalGearStage"])
    dt = [Path(fmus[DRIVETRAIN_MODELS[c]]) for c in ("Wind", "Rotor")] + \
        [Path(fmus["HelicalGearStageDrivetrain"]), Path(fmus[DRIVETRAIN_MODELS["Generator"]])]
    return [pack(Path(sources) / "GearStage", [gs], build_dir / "GearStage.ssp"),
            pack(Path(sources) / "Drivetrain", dt, build_dir / "Drivetrain.ssp")]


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
