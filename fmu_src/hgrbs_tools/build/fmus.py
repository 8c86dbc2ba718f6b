"""Build the project's FMUs: pythonfmu's builder, then the modelDescription.xml finished from the slave's
``VARIABLES`` table.  This is build tooling: it never ships inside an FMU.

pythonfmu 0.7 writes no units, ranges or InitialUnknowns, and leaves canGetAndSetFMUstate false.  Here
its builder makes the archive, then the model description is rewritten with lxml (UnitDefinitions from
``hgrbs.units``, a ``unit`` on every Real, min/max, descriptions, ``initial``, exact start values,
DefaultExperiment, ModelStructure/InitialUnknowns, the state capability flags) and the archive is
re-zipped (a zip member cannot be replaced in place), so that ``fmpy validate`` is clean.

One folder a model, as Reference-FMUs keeps them: ``fmu_src/models/<id>/`` holds the slave script
``<id>.py``, ``model.json`` (its default experiment and reference case), its committed value references
``value_references.csv`` (append-only; it ships beside the script), a ``README.md`` and the committed reference
result ``reference.csv``; the build finds the folders.  Every FMU carries the same two packages
(``SHIPPED``: the physics ``hgrbs`` and the slave glue ``hgrbs_fmi``), its own script, a requirements.txt and a
``documentation/`` folder (the model's README and ``docs/model.md``).

    >>> from hgrbs_tools.build.fmus import build_model
    >>> build_model("HelicalGearStage", Path("build"))      # -> build/HelicalGearStage.fmu
"""
from __future__ import annotations

import importlib.util
import sys
import tempfile
import zipfile
from pathlib import Path

from hgrbs_fmi.value_references import VR_FILE
from hgrbs_fmi.variables import Var

FMI_ORDER = ("ModelExchange", "CoSimulation", "UnitDefinitions", "TypeDefinitions", "LogCategories",
             "DefaultExperiment", "VendorAnnotations", "ModelVariables", "ModelStructure")
_EXPERIMENT_KEYS = {"startTime": "startTime", "start_time": "startTime", "start": "startTime",
                    "stopTime": "stopTime", "stop_time": "stopTime", "stop": "stopTime",
                    "stepSize": "stepSize", "step_size": "stepSize", "step": "stepSize",
                    "tolerance": "tolerance"}


from hgrbs_tools.common.paths import ROOT, SRC
MODELS_DIR = SRC / "models"
SHIPPED = (SRC / "hgrbs", SRC / "hgrbs_fmi")         # what every FMU carries besides its own slave script
REQUIREMENTS = ("numpy>=1.26", "scipy>=1.11", "numba>=0.59")
DOCS = (ROOT / "docs" / "model.md", ROOT / "docs" / "hosts.md")    # copied into each FMU's documentation/


def _find_models() -> dict[str, dict]:
    """One folder a model: every ``fmu_src/models/<Id>/`` with its slave script ``<Id>.py`` and ``model.json``
    (the default experiment, the reference case, extra resources and requirements, whether its state can be
    saved); model identifier -> its ``model.json``."""
    import json
    out = {}
    for d in sorted(p for p in MODELS_DIR.iterdir() if p.is_dir()):
        if (d / f"{d.name}.py").is_file() and (d / "model.json").is_file():
            out[d.name] = json.loads((d / "model.json").read_text(encoding="utf-8"))
    return out


MODEL_FILES = _find_models()
# model identifier -> DefaultExperiment (models/<Id>/model.json "experiment")
MODELS = {m: dict(f["experiment"]) for m, f in MODEL_FILES.items()}
# model identifier -> extra resources (folders, relative to the project root, copied into resources/ under their
# own name) and requirements ("resources", "requirements" in model.json)
MODEL_RESOURCES = {m: tuple(ROOT / r for r in f["resources"]) for m, f in MODEL_FILES.items() if f.get("resources")}
MODEL_REQUIREMENTS = {m: tuple(f["requirements"]) for m, f in MODEL_FILES.items() if f.get("requirements")}
# models whose state cannot be saved (model.json "fmu_state": false; canGetAndSetFMUstate="false", documented)
NO_FMU_STATE = {m for m, f in MODEL_FILES.items() if f.get("fmu_state") is False}


class BuildError(RuntimeError):
    pass


def model_dir(model_id: str) -> Path:
    return MODELS_DIR / model_id


def model_script(model_id: str) -> Path:
    return model_dir(model_id) / f"{model_id}.py"


def build_model(model_id: str, build_dir: Path, loader: bool = True) -> Path:
    """Build ``build_dir/<model_id>.fmu`` from ``fmu_src/models/<model_id>/``; with ``loader``, the C loader
    goes in front of pythonfmu's binary (``hgrbs_tools.build.native``: C hosts without Python load the FMU; without
    a C compiler the FMU stays as pythonfmu built it, said in one line)."""
    if model_id not in MODELS:
        raise BuildError(f"unknown model {model_id!r}; one of {', '.join(MODELS)}")
    with tempfile.TemporaryDirectory(prefix="hgrbs_doc_") as doc:
        doc = Path(doc)
        for f in (model_dir(model_id) / "README.md", *DOCS):
            if f.exists():
                (doc / ("README.md" if f.parent == model_dir(model_id) else f.name)).write_bytes(f.read_bytes())
        # the model's own committed value references ship beside its script (resources/value_references.csv)
        own = [model_dir(model_id) / VR_FILE]
        fmu = build_fmu(model_script(model_id), Path(build_dir) / f"{model_id}.fmu",
                        project_files=[*SHIPPED, *own, *MODEL_RESOURCES.get(model_id, ())],
                        requirements=list(REQUIREMENTS) + list(MODEL_REQUIREMENTS.get(model_id, ())),
                        experiment=MODELS[model_id], documentation=doc,
                        fmu_state=model_id not in NO_FMU_STATE)
    if loader:
        from hgrbs_tools.build.native import find_compiler, install_loader
        if find_compiler() is not None:
            install_loader(fmu)
        elif not _SAID_NO_COMPILER:
            _SAID_NO_COMPILER.append(True)
            print("no C compiler (cc/gcc): the FMUs keep pythonfmu's binary (hosts without Python cannot load them)")
    return fmu


_SAID_NO_COMPILER: list = []        # the one line is said once per process


def build_all(build_dir: Path, loader: bool = True) -> dict[str, Path]:
    """Every model of ``MODELS``; returns model identifier -> FMU path."""
    return {m: build_model(m, build_dir, loader) for m in MODELS}


def load_variables(script: Path) -> list[Var]:
    """Import the slave script from its path under a private module name (so the slave's own module
    name stays free for the FMU runtime) and return its ``VARIABLES`` table."""
    script = Path(script).resolve()
    # the table is read with the installed physics package: a slave script that loads hgrbs from its own
    # folder (hgrbs_fmi.physics.load_hgrbs) then finds it in sys.modules instead of copying the sources
    import hgrbs  # noqa: F401
    name = f"_hgrbs_fmi_meta_{script.stem}"
    spec = importlib.util.spec_from_file_location(name, script)
    mod = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(script.parent))
    try:
        spec.loader.exec_module(mod)
        table = list(mod.VARIABLES)
    finally:
        sys.path.remove(str(script.parent))
    bad = [v for v in table if not isinstance(v, Var)]
    if bad:
        raise BuildError(f"{script.name}: VARIABLES rows must be hgrbs_fmi.Var, got {type(bad[0]).__name__}")
    names = [v.name for v in table]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise BuildError(f"{script.name}: duplicate variable names {sorted(dup)}")
    return table


def build_fmu(script: Path, dest: Path, project_files: list[Path] = [], requirements: list[str] = [],
              experiment: dict | None = None, documentation: Path | None = None, fmu_state: bool = True) -> Path:
    """Build the FMU of slave ``script`` into ``dest`` (a folder, or a path ending in .fmu); returns
    the path of the .fmu.  ``project_files`` (files or folders) and a ``requirements.txt`` listing
    ``requirements`` go into the FMU's resources."""
    from pythonfmu.builder import FmuBuilder

    script = Path(script).resolve()
    table = load_variables(script)
    dest = Path(dest)
    with tempfile.TemporaryDirectory(prefix="hgrbs_fmi_build_") as tmp:
        tmp = Path(tmp)
        files = [Path(p).resolve() for p in project_files]
        if requirements:
            req = tmp / "req" / "requirements.txt"
            req.parent.mkdir()
            req.write_text("".join(f"{r}\n" for r in requirements), encoding="utf-8")
            files.append(req)
        # pythonfmu's builder imports the script by its module name and puts its folder on sys.path;
        # undo both, so a later load of the built FMU in this process imports the packaged copy
        had_module = script.stem in sys.modules
        path_before = list(sys.path)
        try:
            raw = FmuBuilder.build_FMU(script, dest=tmp / "out", project_files=files,
                                       documentation_folder=documentation,
                                       canGetAndSetFMUstate=fmu_state, canSerializeFMUstate=fmu_state)
        finally:
            sys.path[:] = path_before
            if not had_module:
                sys.modules.pop(script.stem, None)
        raw = Path(raw)
        with zipfile.ZipFile(raw) as z:
            md = z.read("modelDescription.xml")
        md = finish_model_description(md, table, experiment, fmu_state)
        out = dest if dest.suffix == ".fmu" else dest / raw.name
        out.parent.mkdir(parents=True, exist_ok=True)
        part = out.with_name(out.name + ".part")
        with zipfile.ZipFile(raw) as zin, zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as zout:
            for item in zin.infolist():
                if item.filename == "modelDescription.xml":
                    zout.writestr("modelDescription.xml", md)
                elif "__pycache__" in Path(item.filename).parts:
                    continue
                else:
                    zout.writestr(item, zin.read(item.filename))
        part.replace(out)     # atomic: a reader never sees a half-written FMU
    return out


def _fmt(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)       # shortest string that round-trips (pythonfmu writes %.16g, which may not)
    return str(v)


def finish_model_description(xml: bytes, table: list[Var], experiment: dict | None,
                             fmu_state: bool = True) -> bytes:
    """Rewrite pythonfmu's modelDescription.xml from the ``VARIABLES`` table (see module docstring)."""
    from lxml import etree

    from hgrbs.units import UNITS, base_attributes

    root = etree.fromstring(xml, etree.XMLParser(remove_blank_text=True))
    by_name = {v.name: v for v in table}
    mv = root.find("ModelVariables")
    svs = list(mv)
    seen = [sv.get("name") for sv in svs]
    missing = [n for n in by_name if n not in seen]
    extra = [n for n in seen if n not in by_name]
    if missing or extra:
        raise BuildError(f"slave registered variables differ from VARIABLES: missing {missing}, extra {extra}")

    cs = root.find("CoSimulation")
    cs.set("canGetAndSetFMUstate", _fmt(bool(fmu_state)))
    cs.set("canSerializeFMUstate", _fmt(bool(fmu_state)))

    used_units: list[str] = []
    for sv in svs:
        v = by_name[sv.get("name")]
        sv.set("description", v.description or v.name)
        if v.causality == "input":
            sv.attrib.pop("initial", None)       # FMI 2.0: inputs carry no initial attribute
        elif v.initial is not None:
            sv.set("initial", v.initial)
        tel = sv[0]
        if tel.tag != v.type:
            raise BuildError(f"variable {v.name}: registered as {tel.tag}, VARIABLES says {v.type}")
        if v.type == "Real":
            if v.unit is None:
                raise BuildError(f"variable {v.name}: every Real needs a unit")
            if v.unit not in UNITS:
                raise BuildError(f"variable {v.name}: unit {v.unit!r} is not in hgrbs.units.UNITS")
            tel.set("unit", v.unit)
            if v.unit not in used_units:
                used_units.append(v.unit)
        if v.has_range:
            if v.min is not None and v.min > float("-inf"):
                tel.set("min", _fmt(float(v.min) if v.type == "Real" else int(v.min)))
            if v.max is not None and v.max < float("inf"):
                tel.set("max", _fmt(float(v.max) if v.type == "Real" else int(v.max)))
        if v.needs_start:
            start = v.start
            if v.type == "Real":
                start = float(start)
            elif v.type == "Integer":
                start = int(start)
            tel.set("start", _fmt(start))
        else:
            tel.attrib.pop("start", None)

    def place(tag: str):
        """Element ``tag`` directly under the root at its schema position (created if absent)."""
        el = root.find(tag)
        if el is None:
            el = etree.Element(tag)
            rank = FMI_ORDER.index(tag)
            after = [c for c in root if c.tag in FMI_ORDER and FMI_ORDER.index(c.tag) < rank]
            if after:
                after[-1].addnext(el)
            else:
                root.insert(0, el)
        return el

    ud = place("UnitDefinitions")
    ud.clear()
    for u in used_units:
        ue = etree.SubElement(ud, "Unit", name=u)
        attrs = base_attributes(u)
        if attrs is not None:   # N/m1.5: half-integer exponent, declared by name only
            etree.SubElement(ue, "BaseUnit", **attrs)

    if experiment:
        de = place("DefaultExperiment")
        de.attrib.clear()
        for k, val in experiment.items():
            if k not in _EXPERIMENT_KEYS:
                raise BuildError(f"experiment key {k!r} is not one of {sorted(set(_EXPERIMENT_KEYS))}")
            de.set(_EXPERIMENT_KEYS[k], _fmt(float(val)))

    ms = root.find("ModelStructure")
    for child in list(ms):
        ms.remove(child)
    idx = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    outs = [v for v in table if v.causality == "output"]
    def unknown(parent, v, deps):
        el = etree.SubElement(parent, "Unknown", index=str(idx[v.name]))
        if deps is not None:          # () -> dependencies="": no dependency (no direct feedthrough)
            bad = [d for d in deps if d not in idx]
            if bad:
                raise BuildError(f"variable {v.name}: dependencies {bad} are not variables of the table")
            el.set("dependencies", " ".join(str(i) for i in sorted(idx[d] for d in deps)))
        return el

    if outs:
        oe = etree.SubElement(ms, "Outputs")
        for v in outs:
            unknown(oe, v, v.depends)
    init = [v for v in table if (v.causality == "output" and v.initial in ("approx", "calculated"))
            or v.causality == "calculatedParameter"]
    if init:
        ie = etree.SubElement(ms, "InitialUnknowns")
        for v in sorted(init, key=lambda v: idx[v.name]):
            unknown(ie, v, v.initial_depends)
    return etree.tostring(root, xml_declaration=True, encoding="UTF-8", pretty_print=True)


# ---- the JIT cache warmed on the building machine ------------------------------------------------------------
def _warm_stop() -> float:
    """Past the clean start's ramp (solver.ramp's default in rules.csv: the stepping after the ramp is another
    compiled path) by 50 ms."""
    from hgrbs.params import SETTING
    return float(SETTING["solver.ramp"].default) + 0.05


WARM_RUN = {"stop_time": _warm_stop(), "output_interval": 1e-3}   # every compiled function a doStep calls
WARM_SYSTEMS = ("Drivetrain.ssp",)     # the turbine: its parts' paths the FMUs' defaults do not take (the table rotor)


def warm(fmus: dict[str, Path], timeout: float = 900.0) -> None:
    """Run every built FMU once through fmpy, each in a fresh process (as a user's first run would), so that
    numba's cache of the physics the FMUs carry (hgrbs_fmi.physics: one copy per content key under
    ~/.cache/hgrbs-fmu) is compiled on the machine that built them.  A run that fails is a BuildError with
    its output: an FMU that does not run is not built."""
    import subprocess
    import sys
    import time
    code = ("import sys; from fmpy import simulate_fmu; "
            f"simulate_fmu(sys.argv[1], stop_time={WARM_RUN['stop_time']!r}, "
            f"output_interval={WARM_RUN['output_interval']!r}, logger=lambda *a: None)")
    for model_id, path in fmus.items():
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=timeout)
        if r.returncode != 0:
            raise BuildError(f"{model_id}: the warm-up run of {path} failed (exit {r.returncode}):\n"
                             f"{r.stdout[-2000:]}{r.stderr[-4000:]}")
        print(f"warm: {model_id} ran {WARM_RUN['stop_time']:g} s in {time.perf_counter() - t0:.1f} s "
              "(its compiled physics is cached on this machine)", flush=True)


def warm_systems(build_dir: Path, timeout: float = 900.0) -> None:
    """Run the SSP systems of WARM_SYSTEMS once (the project's runner, a fresh process) for WARM_RUN's time."""
    import subprocess
    import sys
    import time
    code = ("import sys; from hgrbs_tools.hosts.ssp_runner import run_ssp; "
            f"run_ssp(sys.argv[1], {WARM_RUN['stop_time']!r}, 1e-3, record=[])")
    for name in WARM_SYSTEMS:
        path = Path(build_dir) / name
        t0 = time.perf_counter()
        r = subprocess.run([sys.executable, "-c", code, str(path)], capture_output=True, text=True, timeout=timeout)
        if r.returncode != 0:
            raise BuildError(f"the warm-up run of {path} failed (exit {r.returncode}):\n"
                             f"{r.stdout[-2000:]}{r.stderr[-4000:]}")
        print(f"warm: {name} ran {WARM_RUN['stop_time']:g} s in {time.perf_counter() - t0:.1f} s", flush=True)
