"""Run an SSP 1.0 package (.ssp) of FMI 2.0 Co-Simulation FMUs with a fixed-step Jacobi master.

fmpy reads the structure (``fmpy.ssp.ssd.read_ssd``: components, connectors, connections, bindings) but
neither applies the parameter bindings nor initialises the connectors (its own ``simulate_ssp`` starts every
connector at 0.0).  This runner does both:

1. the package is checked before anything runs: zip members (no ``..``, no absolute path), well-formed
   and schema-valid .ssd/.ssv, every referenced FMU and .ssv present, every bound parameter a settable
   variable of its component, every unit convertible to the FMU's unit (``hgrbs.ssv.read_ssv``), every
   connection between connectors of the same unit (no LinearTransformation is applied);
2. each FMU is instantiated, the component-level ParameterBindings (then the extra ``ssv`` files) are applied
   before initialisation, in the FMU's own units;
3. initial values are propagated as libcosim's ``fixed_step_algorithm`` does: in initialization mode
   N passes (N = number of components) of "set the connected inputs, read the outputs", then
   exitInitializationMode, then the outputs read once more and passed to the inputs (plus one pass that
   sets them and reads the outputs again, so the start-time record is consistent for FMUs whose outputs
   only settle at exitInitializationMode; the inputs are the ones libcosim sets before its first step, so
   the trajectory is the same).  The project's FMUs report their outputs in initialization mode, so for
   them the values are settled before exit and the extra pass changes nothing (``initial_outputs``);
4. each communication step is Jacobi: every FMU steps from the same input values, then all outputs are
   read and transferred (libcosim's fixed-step algorithm is also Jacobi, so the two agree step for step).
   A component may step at a whole multiple of the base step (``step_multiples``: the package's own
   ``org.hgrbs.stepping`` annotation, :data:`STEPPING_NS`, or ``run(..., multiples=...)``; libcosim's
   per-simulator ``stepSizeMultiple`` is the same idea): it sets its inputs and steps by multiple x step at
   the base steps its multiple divides, and its outputs are read and passed on when that step ends (held in
   between).  Every multiple 1 is the plain Jacobi master.

Everything is extracted into one temporary folder that is removed at the end; the only file written
elsewhere is the requested output (CSV, or netCDF through xarray), after a successful run.
"""
from __future__ import annotations

import io
import math
import os
import shutil
import tempfile
import time
import zipfile
from dataclasses import dataclass, field
from pathlib import Path, PurePosixPath
from typing import Mapping

import numpy as np

from hgrbs.ssv import SSC_NS, SSD_NS, SSV_NS  # noqa: F401  (the one place of the SSP namespaces)


# the project's vendor annotation of a system's stepping (ignored by other hosts, as OMSimulator's is by
# this runner): <ssc:Annotation type="org.hgrbs.stepping"><hs:Stepping baseStep="0.002">
# <hs:Component name="Wind" stepMultiple="5"/>...</hs:Stepping></ssc:Annotation> under the System's Annotations
STEPPING_TYPE = "org.hgrbs.stepping"
STEPPING_NS = "urn:hgrbs:ssp:stepping:1"


def package_step(ssp) -> float | None:
    """The communication step a package states for itself: its stepping annotation's base step, else
    OMSimulator's FixedStepMaster stepSize, else None (read from the .ssd in the zip, nothing unpacked)."""
    from lxml import etree
    try:
        with zipfile.ZipFile(ssp) as zf:
            root = etree.fromstring(zf.read("SystemStructure.ssd"))
    except (OSError, KeyError, zipfile.BadZipFile, etree.XMLSyntaxError) as exc:
        raise SSPError(f"{ssp}: cannot read its SystemStructure.ssd ({exc})") from None
    for ann in root.iter(f"{{{SSC_NS}}}Annotation"):
        st = ann.find(f"{{{STEPPING_NS}}}Stepping")
        if ann.get("type") == STEPPING_TYPE and st is not None and st.get("baseStep"):
            return float(st.get("baseStep"))
    for el in root.iter("{*}FixedStepMaster"):
        if el.get("stepSize"):
            return float(el.get("stepSize"))
    return None


class SSPError(ValueError):
    """A bad package or a bad request (names the file, element and value)."""


class SSPRunError(RuntimeError):
    """An FMU failed during the run (carries the FMU's logged messages).  ``partial``: ``(t, {name: array})``
    of what was recorded up to the last completed communication point (None before the first one), so that
    the growth before a failure can be inspected (``run_ssp`` writes it to ``out``)."""

    def __init__(self, message, partial=None):
        super().__init__(message)
        self.partial = partial


# ---- package checks ----------------------------------------------------------------------------------
def _safe_members(zf: zipfile.ZipFile, name: str) -> list[str]:
    out = []
    for m in zf.namelist():
        p = PurePosixPath(m.replace("\\", "/"))
        if p.is_absolute() or m.startswith(("/", "\\")) or (len(m) > 1 and m[1] == ":") or ".." in p.parts:
            raise SSPError(f"{name}: zip member {m!r} has an absolute path or '..': refusing to extract")
        out.append(m)
    return out


def _schema(xsd: str):
    from lxml import etree
    import fmpy
    return etree.XMLSchema(file=os.path.join(os.path.dirname(fmpy.__file__), "ssp", "schema", xsd))


def _parse_valid(path: Path, xsd: str, label: str):
    from lxml import etree
    try:
        tree = etree.parse(str(path))
    except etree.XMLSyntaxError as exc:
        raise SSPError(f"{label}: malformed XML: {exc}") from None
    schema = _schema(xsd)
    if not schema.validate(tree):
        e = schema.error_log.last_error
        raise SSPError(f"{label}: not valid against SSP 1.0 ({xsd}): line {e.line}: {e.message}")
    return tree


def _resolve(root: Path, source: str, label: str, packed: set[str] = frozenset()) -> Path:
    """The path of a package member; ``packed``: members still inside the zip (they need not exist yet)."""
    if "://" in source or source.startswith("/") or ".." in PurePosixPath(source).parts:
        raise SSPError(f"{label}: source {source!r} must be a relative path inside the package")
    p = root / source
    if PurePosixPath(source).as_posix() not in packed and not p.is_file():
        raise SSPError(f"{label}: missing resource {source!r} (not in the package)")
    return p


# ---- model data -----------------------------------------------------------------------------------------
@dataclass
class Component:
    name: str
    source: str
    fmu_path: Path
    md: object = None                   # fmpy ModelDescription
    variables: dict = field(default_factory=dict)
    connectors: dict = field(default_factory=dict)   # name -> (kind, unit)
    bindings: list = field(default_factory=list)     # [(ssv path, prefix, label)]
    fmu: object = None
    unzipdir: str | None = None
    messages: list = field(default_factory=list)


def _fmu_unit(v) -> str | None:
    if v.unit is not None:
        return v.unit
    if v.declaredType is not None and getattr(v.declaredType, "unit", None):
        return v.declaredType.unit
    return None


class SSPRunner:
    """Load, check and run one .ssp.  Use as a context manager (or call ``close``).

    ``ssv``: extra parameter sets (files); ``sets``: ``--set NAME=VALUE`` texts, each typed by its variable (Real
    in the FMU's unit, Integer, String); ``values``: system-level values in memory, ``{"Component.variable":
    value or (value, unit[, type])}`` (or a variable of exactly one component).  All are checked by the same
    rules as a parameter set's (causality, connected inputs, types, units converted to the FMU's) and applied
    in that order after the package's bindings, so a study sets a case's values without writing a file."""

    def __init__(self, ssp: str | Path, ssv: list[str | Path] = (), keep_dir: bool = False,
                 values: Mapping[str, object] | None = None, sets: dict | None = None):
        self.ssp = Path(ssp)
        self.extra_ssv = [Path(p) for p in ssv]
        self.sets = dict(sets or {})          # NAME -> value text (--set NAME=VALUE), applied after the ssv
        self.extra_values = dict(values or {})
        self._tmp = Path(tempfile.mkdtemp(prefix="hgrbs_ssp_"))
        self._keep = keep_dir
        try:
            self._load()
        except BaseException:
            self.close()
            raise

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self):
        for c in getattr(self, "components", []):
            if c.fmu is not None:
                try:
                    c.fmu.terminate()
                except Exception:
                    pass
                try:
                    c.fmu.freeInstance()
                except Exception:
                    pass
                c.fmu = None
        if not self._keep:
            shutil.rmtree(self._tmp, ignore_errors=True)

    # ---- loading and checking ------------------------------------------------------------------------
    def _load(self):
        from fmpy import read_model_description
        from fmpy.ssp.ssd import read_ssd

        name = self.ssp.name
        if not self.ssp.is_file():
            raise SSPError(f"{self.ssp}: no such file")
        try:
            zf = zipfile.ZipFile(self.ssp)
        except zipfile.BadZipFile:
            raise SSPError(f"{name}: not a zip archive (an .ssp is a zip with SystemStructure.ssd)") from None
        with zf:
            members = _safe_members(zf, name)
            if "SystemStructure.ssd" not in members:
                raise SSPError(f"{name}: missing resource 'SystemStructure.ssd'")
            root = self._tmp / "ssp"
            # the XML (structure, parameter sets) only: an FMU is read in memory for its model description
            # here, and written out at run (so listing a system's channels unpacks no FMU)
            zf.extractall(root, [m for m in members if not m.lower().endswith(".fmu")])
            self._fmu_members = {m for m in members if m.lower().endswith(".fmu")}
        tree = _parse_valid(root / "SystemStructure.ssd", "SystemStructureDescription.xsd",
                            f"{name}/SystemStructure.ssd")
        # every referenced file must be there before fmpy opens them
        comps = {}
        for el in tree.getroot().iter(f"{{{SSD_NS}}}Component"):
            cname = el.get("name")
            label = f"{name}/SystemStructure.ssd: component {cname!r}"
            fmu = _resolve(root, el.get("source"), label, self._fmu_members)
            c = Component(cname, el.get("source"), fmu)
            for con in el.iterfind(f"{{{SSD_NS}}}Connectors/{{{SSD_NS}}}Connector"):
                real = con.find(f"{{{SSC_NS}}}Real")
                c.connectors[con.get("name")] = (con.get("kind"), None if real is None else real.get("unit"))
            for pb in el.iterfind(f"{{{SSD_NS}}}ParameterBindings/{{{SSD_NS}}}ParameterBinding"):
                if pb.find(f"{{{SSD_NS}}}ParameterMapping") is not None:
                    raise SSPError(f"{label}: ParameterBinding with a ParameterMapping (.ssm) is not "
                                   "supported by this runner")
                prefix = pb.get("prefix", "")
                src = pb.get("source")
                if src is not None:
                    ssv = _resolve(root, src, f"{label} ParameterBinding")
                    c.bindings.append((ssv, prefix, f"{name}/{src}"))
                else:
                    inline = pb.find(f"{{{SSD_NS}}}ParameterValues/{{{SSV_NS}}}ParameterSet")
                    if inline is not None:
                        from lxml import etree
                        p = self._tmp / f"inline_{cname}_{len(c.bindings)}.ssv"
                        etree.ElementTree(inline).write(str(p))
                        c.bindings.append((p, prefix, f"{label} inline ParameterValues"))
            comps[cname] = c
        for c in comps.values():
            for ssv, _, label in c.bindings:
                _parse_valid(ssv, "SystemStructureParameterValues.xsd", label)
        for p in self.extra_ssv:
            if not p.is_file():
                raise SSPError(f"--ssv {p}: no such file")
            _parse_valid(p, "SystemStructureParameterValues.xsd", str(p))
        # the structure, through fmpy (the .ssd is valid and every file is present by now)
        try:
            self.ssd = read_ssd(str(self.ssp))
        except Exception as exc:
            raise SSPError(f"{name}: fmpy could not read the system: {exc}") from None
        if any(e.__class__.__name__ == "System" for e in self.ssd.system.elements):
            raise SSPError(f"{name}: nested systems are not supported by this runner")
        for el in tree.getroot().iter(f"{{{SSD_NS}}}Connection"):
            if el.find(f"{{{SSC_NS}}}LinearTransformation") is not None or \
                    el.find(f"{{{SSD_NS}}}LinearTransformation") is not None:
                raise SSPError(f"{name}: connection {el.get('startElement')}.{el.get('startConnector')} -> "
                               f"{el.get('endElement')}.{el.get('endConnector')} has a LinearTransformation, "
                               "which this runner does not apply")
        self.components = [comps[e.name] for e in self.ssd.system.elements]
        self.by_name = {c.name: c for c in self.components}
        self.base_step, self.step_multiples = None, {}
        for ann in tree.getroot().iter(f"{{{SSC_NS}}}Annotation"):
            if ann.get("type") != STEPPING_TYPE:
                continue
            st = ann.find(f"{{{STEPPING_NS}}}Stepping")
            label = f"{name}/SystemStructure.ssd: annotation {STEPPING_TYPE}"
            if st is None:
                raise SSPError(f"{label}: no Stepping element in namespace {STEPPING_NS}")
            try:
                self.base_step = float(st.get("baseStep")) if st.get("baseStep") else None
                for ce in st.iterfind(f"{{{STEPPING_NS}}}Component"):
                    self.step_multiples[ce.get("name")] = int(ce.get("stepMultiple"))
            except (TypeError, ValueError) as exc:
                raise SSPError(f"{label}: {exc}") from None
            self._check_multiples(self.step_multiples, label)
        for c in self.components:
            try:
                with zipfile.ZipFile(self.ssp) as zf:
                    c.md = read_model_description(io.BytesIO(zf.read(PurePosixPath(c.source).as_posix())),
                                                  validate=False)
            except Exception as exc:
                raise SSPError(f"{name}: component {c.name!r}: {c.source} is not a readable FMU: {exc}") from None
            if c.md.coSimulation is None:
                raise SSPError(f"{name}: component {c.name!r}: {c.source} has no Co-Simulation interface")
            c.variables = {v.name: v for v in c.md.modelVariables}
            for cn, (kind, unit) in c.connectors.items():
                v = c.variables.get(cn)
                if v is None:
                    raise SSPError(f"{name}: connector {c.name}.{cn} is not a variable of {c.source}")
                if unit is not None and _fmu_unit(v) is not None and unit != _fmu_unit(v):
                    raise SSPError(f"{name}: connector {c.name}.{cn} has unit {unit!r}, the FMU variable has "
                                   f"{_fmu_unit(v)!r}")
        self.connections = []
        for el in tree.getroot().iter(f"{{{SSD_NS}}}Connection"):
            a, ac, b, bc = (el.get("startElement"), el.get("startConnector"), el.get("endElement"),
                            el.get("endConnector"))
            if a is None or b is None:
                raise SSPError(f"{name}: connection {a}.{ac} -> {b}.{bc}: system-level connectors are not "
                               "supported by this runner")
            for comp, con in ((a, ac), (b, bc)):
                if comp not in self.by_name or con not in self.by_name[comp].connectors:
                    raise SSPError(f"{name}: connection {a}.{ac} -> {b}.{bc}: {comp}.{con} is not a connector")
            ua, ub = self.by_name[a].connectors[ac][1], self.by_name[b].connectors[bc][1]
            if ua != ub:
                raise SSPError(f"{name}: connection {a}.{ac} [{ua}] -> {b}.{bc} [{ub}]: units differ "
                               "(no LinearTransformation is applied)")
            va, vb = self.by_name[a].variables[ac], self.by_name[b].variables[bc]
            if va.type != "Real" or vb.type != "Real":
                raise SSPError(f"{name}: connection {a}.{ac} -> {b}.{bc}: only Real connections are supported")
            self.connections.append((a, ac, b, bc))
        self._connected_inputs = {(b, bc) for _, _, b, bc in self.connections}
        # all parameter values, checked (name, causality, unit) before any FMU is loaded
        self.values: dict[str, dict[str, tuple]] = {c.name: {} for c in self.components}
        for c in self.components:
            for ssv, prefix, label in c.bindings:
                self._bind(c, ssv, prefix, label)
        for p in self.extra_ssv:
            self._bind_extra(p)
        if self.sets:
            self._bind_sets(self.sets)
        if self.extra_values:
            self._bind_values(self.extra_values, "values")

    def _bind_sets(self, sets: dict):
        """``--set NAME=VALUE``: each value text typed by its variable (Real in the FMU's unit, Integer,
        String), then bound as values in memory (the same checks)."""
        vals = {}
        for n, text in sets.items():
            c, var, _ = self._owner(n, f"--set {n}={text}")
            v = c.variables[var]
            try:
                if v.type == "Real":
                    vals[f"{c.name}.{var}"] = float(text)
                elif v.type in ("Integer", "Enumeration"):
                    vals[f"{c.name}.{var}"] = int(text)
                elif v.type == "String":
                    vals[f"{c.name}.{var}"] = str(text)
                else:
                    raise SSPError(f"--set {n}={text}: {c.name}.{var} has type {v.type}, not supported; "
                                   "allowed: Real, Integer, String")
            except ValueError:
                raise SSPError(f"--set {n}={text}: {c.name}.{var} is {v.type}"
                               + (f" [{_fmu_unit(v)}]" if v.type == "Real" and _fmu_unit(v) else "")
                               + f"; {text!r} is not " + ("a number" if v.type == "Real" else "an integer")) from None
        self._bind_values(vals, "--set")

    def _bind(self, c: Component, ssv: Path, prefix: str, label: str, only: set | None = None):
        from lxml import etree

        from hgrbs.params import ParameterError
        from hgrbs.ssv import read_ssv
        params = [p.get("name") for p in etree.parse(str(ssv)).getroot().iter(f"{{{SSV_NS}}}Parameter")]
        expected = {}
        for n in params:
            if only is not None and n not in only:
                continue
            if prefix and not n.startswith(prefix):
                raise SSPError(f"{label}: parameter {n!r} does not start with the binding prefix {prefix!r}")
            v = self._bindable(c, n[len(prefix):], n, label)
            expected[n] = _fmu_unit(v) or "1"
        try:
            vals = read_ssv(ssv, expected_units=expected)
        except ParameterError as exc:
            raise SSPError(f"{label}: unit mismatch for {c.name}: {exc}") from None
        except ValueError as exc:
            raise SSPError(f"{label}: {exc}") from None
        for n in expected:
            self._store(c, n[len(prefix):], vals[n][0], label)

    def _bindable(self, c: Component, var: str, name: str, label: str):
        """The FMU variable ``var`` of ``c`` if a parameter set may set it (the rules of every binding)."""
        v = c.variables.get(var)
        if v is None:
            raise SSPError(f"{label}: parameter {name!r} is not a variable of component {c.name!r} "
                           f"({c.source})")
        if v.causality not in ("parameter", "input"):
            raise SSPError(f"{label}: {c.name}.{var} has causality {v.causality!r}; only parameters and "
                           "inputs can be bound")
        if (c.name, var) in self._connected_inputs:
            raise SSPError(f"{label}: {c.name}.{var} is an input driven by a connection; it cannot be "
                           "set by a parameter set")
        return v

    def _store(self, c: Component, var: str, value, label: str):
        v = c.variables[var]
        if v.type == "String":
            if not isinstance(value, str):
                raise SSPError(f"{label}: {c.name}.{var} is a String; the set gives the number {value!r} "
                               "(write it as ssv:String)")
        elif isinstance(value, str):
            raise SSPError(f"{label}: {c.name}.{var} is {v.type}; the set gives the string {value!r} "
                           f"(ssv:String); allowed: a {v.type} value")
        elif v.type == "Integer" or v.type == "Enumeration":
            if value != int(value):
                raise SSPError(f"{label}: {c.name}.{var} = {value!r} must be an integer")
        elif v.type != "Real":
            raise SSPError(f"{label}: {c.name}.{var} has type {v.type}, not supported")
        self.values[c.name][var] = (value, v)

    def _owner(self, n: str, label: str) -> tuple[Component, str, str]:
        """(component, variable, prefix) of a system-level name: ``Component.variable``, or a variable that
        exactly one component can take."""
        comp, _, rest = n.partition(".")
        if comp in self.by_name and rest in self.by_name[comp].variables:
            return self.by_name[comp], rest, f"{comp}."
        owners = [c.name for c in self.components if n in c.variables
                  and c.variables[n].causality in ("parameter", "input")]
        if not owners:
            raise SSPError(f"{label}: parameter {n!r} is not a variable of any component "
                           f"({', '.join(self.by_name)})")
        if len(owners) > 1:
            raise SSPError(f"{label}: parameter {n!r} is ambiguous (a variable of {', '.join(owners)}): "
                           f"write it as Component.{n}")
        return self.by_name[owners[0]], n, ""

    def _bind_values(self, values: Mapping[str, object], label: str):
        """Values in memory: ``{name: value}`` in the FMU variable's unit, or ``(value, unit[, type])`` with
        the unit converted to the FMU's as a parameter set's is."""
        from hgrbs.params import ParameterError
        from hgrbs.ssv import convert_unit
        for n, spec in values.items():
            c, var, _ = self._owner(n, label)
            v = self._bindable(c, var, n, label)
            value, unit = (spec[0], spec[1] if len(spec) > 1 else None) if isinstance(spec, tuple) else (spec, None)
            want = _fmu_unit(v) or "1"
            if v.type == "String" or isinstance(value, str):
                self._store(c, var, value, label)            # a String (or a string where a number goes)
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise SSPError(f"{label}: {n} = {value!r} is not a number")
            if unit not in (None, "", want):
                try:
                    value = convert_unit(n, float(value), unit, want, label)
                except ParameterError as exc:
                    raise SSPError(f"{label}: unit mismatch for {c.name}: {exc}") from None
            self._store(c, var, value, label)

    def _bind_extra(self, path: Path, label: str | None = None):
        """An extra parameter set: names ``Component.variable``, or a variable of exactly one component."""
        from lxml import etree
        names = [p.get("name") for p in etree.parse(str(path)).getroot().iter(f"{{{SSV_NS}}}Parameter")]
        groups: dict[str, list[str]] = {}
        for n in names:
            c, _, prefix = self._owner(n, str(path))
            groups.setdefault(c.name + ("|prefixed" if prefix else ""), []).append(n)
        for key, ns in groups.items():
            comp, _, pre = key.partition("|")
            c = self.by_name[comp]
            self._bind(c, path, f"{comp}." if pre else "", label or str(path), only=set(ns))

    # ---- running -------------------------------------------------------------------------------------
    def _logger(self):
        from hgrbs_tools.hosts.fmpy_host import fmi2_callbacks

        def log(instance, label, message):
            c = self.by_name.get(instance)
            if c is not None:
                c.messages.append(f"[{label.upper()}] {message}")
        return fmi2_callbacks(log)

    def _call(self, c: Component, what: str, fn, *args):
        from fmpy.fmi1 import FMICallException
        try:
            return fn(*args)
        except FMICallException as exc:
            msgs = "; ".join(c.messages[-5:]) or "no message logged"
            raise SSPRunError(f"component {c.name!r}: {what} failed ({exc}): {msgs}") from None

    def _check_multiples(self, multiples: dict, label: str) -> None:
        for n, m in multiples.items():
            if n not in self.by_name:
                raise SSPError(f"{label}: step multiple of {n!r}, which is not a component "
                               f"({', '.join(self.by_name)})")
            if not (isinstance(m, int) and m >= 1):
                raise SSPError(f"{label}: stepMultiple of {n!r} = {m!r}; allowed: an integer >= 1")

    def run(self, stop: float, step: float, start: float = 0.0, record: list[str] | None = None,
            record_every: int = 1, zero_first_inputs: bool = False, multiples: dict | None = None):
        """Run from ``start`` to ``stop`` with communication step ``step``; returns
        ``(t, {"Component.variable": array})``.  ``record``: names (default: every output connector).
        ``zero_first_inputs``: the first step takes every connected input at 0.0, as fmpy's own
        ``simulate_ssp`` does (it starts every connector at 0.0 and reads no initial output); for comparing
        with it, the run is otherwise the same.  ``multiples``: component -> step multiple of ``step``
        (default: the package's stepping annotation, ``step_multiples``; ``{}``: every component at
        ``step``); stop - start must then be a whole number of the largest multiple's steps."""
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave, fmi2Real, fmi2ValueReference

        if getattr(self, "_ran", False):
            raise SSPError("this SSPRunner has run already: create a new one for another run")
        if not (math.isfinite(step) and step > 0):
            raise SSPError(f"step = {step!r} s is not allowed; allowed: finite, > 0")
        if not (math.isfinite(stop) and stop >= start):
            raise SSPError(f"stop = {stop!r} s is not allowed; allowed: finite, >= start ({start})")
        if record is None:
            record = [f"{c.name}.{n}" for c in self.components for n, (k, _) in c.connectors.items()
                      if k == "output"]
        rec = []
        for r in record:
            comp, _, var = r.partition(".")
            c = self.by_name.get(comp)
            if c is None or var not in c.variables:
                raise SSPError(f"record {r!r}: not Component.variable of this system "
                               f"(components: {', '.join(self.by_name)})")
            if c.variables[var].type != "Real":
                raise SSPError(f"record {r!r}: only Real variables can be recorded")
            rec.append((c, c.variables[var].valueReference))
        n_steps = int(round((stop - start) / step))
        if abs(start + n_steps * step - stop) > 1e-9 * max(1.0, abs(stop)):
            raise SSPError(f"stop - start = {stop - start!r} s is not a whole number of steps of {step!r} s")
        mult = dict(self.step_multiples if multiples is None else multiples)
        self._check_multiples(mult, "multiples")
        mult = {c.name: int(mult.get(c.name, 1)) for c in self.components}
        for n, m in mult.items():
            if n_steps % m:
                raise SSPError(f"stop - start = {stop - start!r} s is not a whole number of {n}'s steps of "
                               f"{m} x {step!r} s (its step multiple)")
        self.multiples_used = mult

        self._ran = True
        self._cb = self._logger()
        with zipfile.ZipFile(self.ssp) as zf:
            for c in self.components:
                if not c.fmu_path.is_file():
                    zf.extract(PurePosixPath(c.source).as_posix(), self._tmp / "ssp")
        for c in self.components:
            c.unzipdir = extract(str(c.fmu_path), unzipdir=str(self._tmp / "fmu" / c.name))
            c.fmu = FMU2Slave(guid=c.md.guid, unzipDirectory=c.unzipdir,
                              modelIdentifier=c.md.coSimulation.modelIdentifier, instanceName=c.name)
            self._call(c, "instantiate", c.fmu.instantiate, False, self._cb, True)
            self._call(c, "setupExperiment", c.fmu.setupExperiment, None, start, None)
            for var, (value, v) in self.values[c.name].items():
                if v.type == "Real":
                    self._call(c, f"setReal({var})", c.fmu.setReal, [v.valueReference], [float(value)])
                elif v.type == "String":
                    self._call(c, f"setString({var})", c.fmu.setString, [v.valueReference], [str(value)])
                else:
                    self._call(c, f"setInteger({var})", c.fmu.setInteger, [v.valueReference], [int(value)])
            if c.messages and any(m.startswith(("[ERROR]", "[FATAL]")) for m in c.messages):
                raise SSPRunError(f"component {c.name!r}: refused a bound parameter: {'; '.join(c.messages)}")

        # value buffers: per component, outputs it provides (connection sources + recorded) and inputs
        outs = {c.name: [] for c in self.components}
        for a, ac, _, _ in self.connections:
            vr = self.by_name[a].variables[ac].valueReference
            if vr not in outs[a]:
                outs[a].append(vr)
        for c, vr in rec:
            if vr not in outs[c.name]:
                outs[c.name].append(vr)
        ins = {c.name: [] for c in self.components}
        for _, _, b, bc in self.connections:
            ins[b].append(self.by_name[b].variables[bc].valueReference)
        buf = {}
        for c in self.components:
            o, i = outs[c.name], ins[c.name]
            buf[c.name] = ((fmi2ValueReference * len(o))(*o), (fmi2Real * len(o))(), len(o),
                           (fmi2ValueReference * len(i))(*i), (fmi2Real * len(i))(), len(i))
        # connections as (source buffer, index, target buffer, index)
        links = []
        for a, ac, b, bc in self.connections:
            ia = outs[a].index(self.by_name[a].variables[ac].valueReference)
            ib = ins[b].index(self.by_name[b].variables[bc].valueReference)
            links.append((buf[a][1], ia, buf[b][4], ib))
        recix = [(buf[c.name][1], outs[c.name].index(vr)) for c, vr in rec]
        comps = [(c, c.fmu, c.fmu.component, buf[c.name]) for c in self.components]

        def get_all():
            for c, f, h, (vr_o, val_o, n_o, *_rest) in comps:
                if n_o:
                    self._call(c, "getReal", f.fmi2GetReal, h, vr_o, n_o, val_o)

        def transfer():
            for src, ia, dst, ib in links:
                dst[ib] = src[ia]

        def set_all():
            for c, f, h, (_, _, _, vr_i, val_i, n_i) in comps:
                if n_i:
                    self._call(c, "setReal", f.fmi2SetReal, h, vr_i, n_i, val_i)

        def snapshot():
            return {f"{c.name}.{var}": float(buf[c.name][1][j]) for c in self.components
                    for j, var in enumerate(vr_name[c.name][vr] for vr in outs[c.name])}

        vr_name = {c.name: {v.valueReference: n for n, v in c.variables.items() if v.type == "Real"}
                   for c in self.components}
        for c in self.components:
            self._call(c, "enterInitializationMode", c.fmu.enterInitializationMode)
        # libcosim: N passes in initialization mode; the first one sets nothing (an input keeps its start
        # value until a connected output has been read)
        for i in range(len(self.components)):
            if i > 0:
                set_all()
            get_all()
            transfer()
        set_all()
        in_init = snapshot()
        for c in self.components:
            self._call(c, "exitInitializationMode", c.fmu.exitInitializationMode)
            if any(m.startswith(("[ERROR]", "[FATAL]")) for m in c.messages):
                raise SSPRunError(f"component {c.name!r}: initialisation failed: {'; '.join(c.messages[-5:])}")
        get_all()
        transfer()
        after_exit = snapshot()
        # one more pass so that the outputs recorded at the start time see the post-initialisation inputs
        # (outputs with direct feedthrough, e.g. P_gen = T_gen * omega_gen), for FMUs whose outputs only
        # settle at exitInitializationMode.  These are the values every input gets before the first step
        # anyway (libcosim sets them there), so the run is unchanged.  The project's FMUs report their
        # outputs in initialization mode, so for them this pass changes nothing: ``initial_outputs`` keeps
        # the three snapshots (the tests compare them).
        set_all()
        get_all()
        transfer()
        self.initial_outputs = {"initialization_mode": in_init, "after_exit": after_exit,
                                "after_extra_pass": snapshot()}

        n_rec = n_steps // record_every + 1
        t_out = np.empty(n_rec)
        data = np.empty((n_rec, len(rec)))

        stored = [0]

        def store(k, t):
            t_out[k] = t
            data[k] = [b[i] for b, i in recix]
            stored[0] = k + 1

        store(0, start)
        if zero_first_inputs:
            for _, _, dst, ib in links:
                dst[ib] = 0.0
        # the stepping loop calls the FMI functions directly (fmpy raises FMICallException on a status
        # worse than warning); ``cur`` names the component of the call in flight for the error message
        clock = time.perf_counter
        spent = [0.0] * len(comps)          # wall time in each component's doStep (self.timing)
        # the raw ctypes functions (fmpy's wrappers add ~2 us of Python per call, 11 calls per step):
        # each returns the fmi2Status, checked here (> fmi2Warning is a failure)
        def raw(f, name):
            return f._functions[name] if hasattr(f, "_functions") else getattr(f, name)

        index = {c.name: j for j, (c, *_r) in enumerate(comps)}
        getters = [(raw(f, "fmi2GetReal"), h, b[0], b[1], b[2], c, index[c.name])
                   for c, f, h, b in comps if b[2]]
        setters = [(raw(f, "fmi2SetReal"), h, b[3], b[4], b[5], c, index[c.name])
                   for c, f, h, b in comps if b[5]]
        spent_io = [0.0] * len(comps)       # wall time in each component's setReal + getReal
        steppers = [(j, raw(f, "fmi2DoStep"), h, c) for j, (c, f, h, _) in enumerate(comps)]
        # per base step of the cycle (the multiples' least common multiple): who sets its inputs and steps at
        # its start (by multiple x step), who is read at its end; every multiple 1: all of them, every step
        m_of = [mult[c.name] for c, *_r in comps]
        lcm = math.lcm(*m_of)
        starting = [[x for x in setters if k % m_of[x[6]] == 0] for k in range(lcm)]
        stepping = [[(j, fn, h, c, m_of[j] * step) for j, fn, h, c in steppers if k % m_of[j] == 0]
                    for k in range(lcm)]
        ending = [[x for x in getters if (k + 1) % m_of[x[6]] == 0] for k in range(lcm)]
        status_names = {2: "fmi2Discard", 3: "fmi2Error", 4: "fmi2Fatal", 5: "fmi2Pending"}

        def failed(c, what, st):
            msgs = "; ".join(c.messages[-5:]) or "no message logged"
            n = stored[0]
            partial = (t_out[:n].copy(), {r: data[:n, j].copy() for j, r in enumerate(record)})
            return SSPRunError(f"component {c.name!r}: {what} returned {status_names.get(st, st)}: {msgs}", partial)

        t = start
        for k in range(1, n_steps + 1):
            r = (k - 1) % lcm
            for fn, h, vr, val, n, c, j in starting[r]:
                t0 = clock()
                st = fn(h, vr, n, val)
                spent_io[j] += clock() - t0
                if st > 1:
                    raise failed(c, f"setReal at t = {t:.9g} s", st)
            for j, fn, h, c, dt in stepping[r]:
                t0 = clock()
                st = fn(h, t, dt, 1)
                spent[j] += clock() - t0
                if st > 1:
                    raise failed(c, f"doStep at t = {t:.9g} s", st)
            t = start + k * step
            for fn, h, vr, val, n, c, j in ending[r]:
                t0 = clock()
                st = fn(h, vr, n, val)
                spent_io[j] += clock() - t0
                if st > 1:
                    raise failed(c, f"getReal at t = {t:.9g} s", st)
            for src, ia, dst, ib in links:
                dst[ib] = src[ia]
            if k % record_every == 0:
                store(k // record_every, t)
        self.timing = {c.name: spent[j] for j, (c, *_r) in enumerate(comps)}
        self.timing_io = {c.name: spent_io[j] for j, (c, *_r) in enumerate(comps)}
        return t_out, {r: data[:, j].copy() for j, r in enumerate(record)}


def run_ssp(ssp, stop: float, step: float, ssv=(), record=None, out=None, start: float = 0.0,
            record_every: int = 1, values=None, sets: dict | None = None):
    """Load, run and (optionally) write the result; returns ``(t, {name: array})``.  ``sets``: NAME -> value
    text (``--set NAME=VALUE``), applied after ``ssv``; ``values``: system-level values in memory
    (:class:`SSPRunner`)."""
    out = None if out is None else Path(out)
    if out is not None and out.suffix.lower() not in (".csv", ".nc"):
        raise SSPError(f"--out {out}: the output must be a .csv or a .nc (netCDF) file")
    if out is not None and not out.parent.is_dir():
        raise SSPError(f"--out {out}: folder {out.parent} does not exist")
    with SSPRunner(ssp, ssv, values=values, sets=sets) as r:
        try:
            t, res = r.run(stop, step, start, record, record_every)
        except SSPRunError as exc:
            # what was recorded before the failure is written, and the message says so
            if out is not None and exc.partial is not None and len(exc.partial[0]) > 1:
                t, res = exc.partial
                write_result(out, t, res, _units(r, res), Path(ssp).name)
                raise SSPRunError(f"{exc}; the results up to t = {t[-1]:.9g} s ({len(t)} samples) are "
                                  f"written to {out}", exc.partial) from None
            raise
        units = _units(r, res)
    if out is not None:
        write_result(out, t, res, units, Path(ssp).name)
    return t, res


def _units(r: SSPRunner, res: dict) -> dict:
    return {n: _fmu_unit(r.by_name[n.partition('.')[0]].variables[n.partition('.')[2]]) or "1" for n in res}


def write_result(path: Path, t, res: dict, units: dict, source: str = ""):
    path = Path(path)
    if path.suffix.lower() == ".nc":
        import xarray as xr
        ds = xr.Dataset({n: ("time", v, {"units": units.get(n, "1")}) for n, v in res.items()},
                        coords={"time": ("time", t, {"units": "s"})}, attrs={"source": source})
        ds.to_netcdf(path, engine="h5netcdf")
    else:
        header = ",".join(["time [s]"] + [f"{n} [{units.get(n, '1')}]" for n in res])
        np.savetxt(path, np.column_stack([t] + list(res.values())), delimiter=",", header=header, comments="",
                   fmt="%.17g")
    return path
