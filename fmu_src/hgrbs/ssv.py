"""SSP 1.0 parameter sets (.ssv), read and written with lxml, and the SSP namespaces (the one place that
names them: the SSP runner and the system writer import them from here).  Units are converted at this edge
through the BaseUnit definitions of the file and of ``units.py``.
"""
from __future__ import annotations

from pathlib import Path
from typing import Mapping

from . import units as _units
from .errors import ParameterError

SSD_NS = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC_NS = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV_NS = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"


class SSVError(ValueError):
    pass


def read_ssv(path: str | Path, expected_units: Mapping[str, str] | None = None) -> dict[str, tuple[float, str]]:
    """Parse an SSV file into ``{name: (value_in_expected_unit, expected_unit)}`` (ssv:String values come
    back as str with unit "").

    Values are converted to the expected unit of their name in ``expected_units`` (a name not in it, or no
    mapping at all: the value stays in the file's unit); a unit of another dimension, or an unknown unit
    name without a BaseUnit definition, is an error."""
    from lxml import etree

    path = Path(path)
    try:
        root = etree.parse(str(path)).getroot()
    except (OSError, etree.XMLSyntaxError) as exc:
        raise SSVError(f"{path.name}: not a readable XML parameter set: {exc}") from None
    if etree.QName(root).localname != "ParameterSet" or etree.QName(root).namespace != SSV_NS:
        raise SSVError(f"{path.name}: root element is {root.tag}, expected ssv:ParameterSet ({SSV_NS})")
    defined: dict[str, tuple[dict[str, int], float, float]] = {}
    for u in root.iter(f"{{{SSC_NS}}}Unit"):
        bu = u.find(f"{{{SSC_NS}}}BaseUnit")
        if bu is not None:
            exps = {k: int(bu.get(k, 0)) for k in _units.BASE}
            defined[u.get("name")] = (exps, float(bu.get("factor", 1.0)), float(bu.get("offset", 0.0)))
    exp_units = dict(expected_units) if expected_units is not None else {}
    out: dict[str, tuple[float, str]] = {}
    for par in root.iter(f"{{{SSV_NS}}}Parameter"):
        name = par.get("name")
        vel = next((c for c in par if isinstance(c.tag, str)), None)
        if vel is None or vel.get("value") is None:
            raise SSVError(f"{path.name}: parameter '{name}' has no value")
        kind = etree.QName(vel).localname
        raw = vel.get("value")
        if kind == "String":          # e.g. the FMU's solver.method: passed on as it is, no unit
            out[name] = (raw, "")
            continue
        if kind == "Boolean":
            value = 1.0 if raw in ("true", "1") else 0.0
        elif kind in ("Real", "Integer", "Enumeration"):
            try:
                value = float(raw)
            except ValueError:
                raise SSVError(f"{path.name}: parameter '{name}' value {raw!r} is not a number") from None
        else:
            raise SSVError(f"{path.name}: parameter '{name}' has unsupported type ssv:{kind}")
        unit = vel.get("unit")
        want = exp_units.get(name)
        if unit is not None and want is not None and unit != want:
            value = convert_unit(name, value, unit, want, path.name, defined)
        out[name] = (value, want or unit or "")
    return out


def convert_unit(name, value, unit, want, fname="values", defined=None):
    """Convert ``value`` in ``unit`` to ``want`` through both units' BaseUnit definitions (``defined``: a
    parameter set's own unit definitions, else the project's table); a ParameterError naming ``name``."""
    src = (defined or {}).get(unit) or _units.UNITS.get(unit)
    dst = _units.UNITS.get(want)
    if src is None or dst is None:
        raise ParameterError(name, f"{value!r} {unit}", f"a value in {want}",
                             reason=f"given in unit '{unit}' that cannot be converted (in {fname})")
    (se, sf, so), (de, df, do) = src, dst
    if not _units.same_dimension(se, de):
        raise ParameterError(name, f"{value!r} {unit}", f"a value in {want}",
                             reason=f"given in unit '{unit}' of another dimension (in {fname})")
    return ((value * sf + so) - do) / df


def write_ssv(path: str | Path, values: Mapping[str, tuple[float, str, str]], name: str = "parameters",
              descriptions: Mapping[str, str] | None = None) -> Path:
    """Write ``{name: (value, unit, kind)}`` as an SSP 1.0 parameter set with its unit definitions."""
    from lxml import etree

    path = Path(path)
    nsmap = {"ssv": SSV_NS, "ssc": SSC_NS}
    root = etree.Element(f"{{{SSV_NS}}}ParameterSet", nsmap=nsmap, version="1.0", name=name)
    pars = etree.SubElement(root, f"{{{SSV_NS}}}Parameters")
    used = []
    for pname, (value, unit, kind) in values.items():
        p = etree.SubElement(pars, f"{{{SSV_NS}}}Parameter", name=pname)
        if descriptions and pname in descriptions:
            p.set("description", descriptions[pname])
        if kind == "Integer":
            etree.SubElement(p, f"{{{SSV_NS}}}Integer", value=str(int(value)))
        elif kind == "String":                     # e.g. the controller's discon_in: as it is, no unit
            etree.SubElement(p, f"{{{SSV_NS}}}String", value=str(value))
        else:
            r = etree.SubElement(p, f"{{{SSV_NS}}}Real", value=repr(float(value)))
            # SSC 1.0 requires a BaseUnit with integer exponents; N/m1.5 has none, so such a value is
            # written without a unit attribute and read as the model's unit.
            if _units.UNITS.get(unit) is not None:
                r.set("unit", unit)
                if unit not in used:
                    used.append(unit)
    if used:
        us = etree.SubElement(root, f"{{{SSV_NS}}}Units")
        for u in used:
            ue = etree.SubElement(us, f"{{{SSC_NS}}}Unit", name=u)
            etree.SubElement(ue, f"{{{SSC_NS}}}BaseUnit", **_units.base_attributes(u))
    path.parent.mkdir(parents=True, exist_ok=True)
    etree.ElementTree(root).write(str(path), xml_declaration=True, encoding="UTF-8", pretty_print=True)
    return path
