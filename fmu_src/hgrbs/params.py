"""Parameters: one validated, typed object in SI, built from defaults (the reconstructed Table 1 in
``parameters.csv``) or from an SSP 1.0 parameter set (.ssv).  Units are converted once, here, at the edge.

Every rule is data: ``rules.csv`` states for every row of ``parameters.csv`` its type and valid range, and
holds the FMU-level settings (``n_max``, ``solver.*``) with default, unit and description.  The drivetrain
components' tables (``turbine/parameters.csv``) are read by the same code (:func:`load_table`).

Range notation (the ``range`` column): an interval ``(lo, hi)``, ``[lo, hi]``, ``(lo, hi]`` or ``[lo, hi)``
whose bounds are numbers, ``inf``/``-inf``, arithmetic on numbers and ``pi`` (``pi/2``), or the name of another
variable (``[0, n_max]``, ``(bearing1.d_b, inf)``); or a set ``{0, 1}``, ``{RK4, DP5}``.  A number is always
required to be finite.
"""
from __future__ import annotations

import ast
import csv
import math
import re
from dataclasses import dataclass, replace as _dc_replace
from importlib import resources
from pathlib import Path
from typing import Iterable, Mapping

from .errors import ParameterError

NB_MAX = 16  # balls per bearing the compiled kernel's padded ball loop holds (see kernel.py); rules.csv's
             # N_b ranges are checked against it when the table loads

INF = math.inf

PARAMETERS_CSV = "parameters.csv"
RULES_CSV = "rules.csv"
KINDS = ("Real", "Integer", "String")


def _fmt(x) -> str:
    """A number as a person writes it: 3000, 0.001, 1e-14, inf."""
    if isinstance(x, str):
        return x
    x = float(x)
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return f"{x:g}"


@dataclass(frozen=True)
class Rule:
    """Valid range of one value: an interval (open or closed ends) or a set of allowed values.

    A bound may name another variable (``lo_ref``/``hi_ref``); it is resolved from a context mapping when
    checked.  ``lo``/``hi`` are then the loosest static bound (that of the named variable's own range), what
    a model description can state as min/max."""
    lo: float = -INF
    hi: float = INF
    lo_open: bool = False
    hi_open: bool = False
    allowed: tuple | None = None
    lo_ref: str | None = None
    hi_ref: str | None = None
    text: str = ""

    @property
    def refs(self) -> tuple[str, ...]:
        return tuple(r for r in (self.lo_ref, self.hi_ref) if r is not None)

    def bounds(self, context: Mapping | None = None) -> tuple[float, float]:
        """(lo, hi) with the named bounds taken from ``context`` (KeyError if it lacks one)."""
        lo = float(context[self.lo_ref]) if self.lo_ref is not None else self.lo
        hi = float(context[self.hi_ref]) if self.hi_ref is not None else self.hi
        return lo, hi

    def ok(self, v, context: Mapping | None = None) -> bool:
        if self.allowed is not None:
            return v in self.allowed and (isinstance(v, str) or math.isfinite(v))
        if isinstance(v, str) or not math.isfinite(v):
            return False
        lo, hi = self.bounds(context)
        if v < lo or (self.lo_open and v == lo):
            return False
        if v > hi or (self.hi_open and v == hi):
            return False
        return True

    def describe(self, context: Mapping | None = None) -> str:
        if self.allowed is not None:
            return "one of {" + ", ".join(_fmt(a) for a in self.allowed) + "}"
        lo, hi = self.bounds(context)
        lb = "(" if self.lo_open or lo == -INF else "["
        rb = ")" if self.hi_open or hi == INF else "]"
        return f"finite, in {lb}{_fmt(lo)}, {_fmt(hi)}{rb}"


# ---- the range notation ------------------------------------------------------------------------------------
_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z0-9_]+)*\Z")
_CONST = {"inf": INF, "pi": math.pi}


def _number(text: str, where: str) -> float:
    """A bound: a number, inf, or arithmetic (+ - * /) on numbers and pi; no other names, no calls."""
    def ev(node):
        if isinstance(node, ast.Expression):
            return ev(node.body)
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) \
                and not isinstance(node.value, bool):
            return float(node.value)
        if isinstance(node, ast.Name) and node.id in _CONST:
            return _CONST[node.id]
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            x = ev(node.operand)
            return -x if isinstance(node.op, ast.USub) else x
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
            a, b = ev(node.left), ev(node.right)
            if isinstance(node.op, ast.Add):
                return a + b
            if isinstance(node.op, ast.Sub):
                return a - b
            return a * b if isinstance(node.op, ast.Mult) else a / b
        raise ValueError(f"{where}: bound {text!r} is not a number, inf, pi arithmetic or a variable name")
    try:
        return ev(ast.parse(text.strip(), mode="eval"))
    except SyntaxError:
        raise ValueError(f"{where}: bound {text!r} is not a number, inf, pi arithmetic or a variable "
                         "name") from None


def parse_range(text: str, kind: str = "Real", where: str = "range") -> Rule:
    """Parse the table's range notation into a :class:`Rule` (named bounds left unresolved: lo/hi +-inf)."""
    t = text.strip()
    if len(t) < 2:
        raise ValueError(f"{where}: empty range {text!r}")
    if t[0] == "{" and t[-1] == "}":
        items = [i.strip() for i in t[1:-1].split(",") if i.strip()]
        if not items:
            raise ValueError(f"{where}: empty set {text!r}")
        if kind == "String":
            allowed = tuple(items)
        elif kind == "Integer":
            vals = [_number(i, where) for i in items]
            if any(v != int(v) for v in vals):
                raise ValueError(f"{where}: {text!r} holds a non-integer for an Integer")
            allowed = tuple(int(v) for v in vals)
        else:
            allowed = tuple(_number(i, where) for i in items)
        return Rule(allowed=allowed, text=t)
    if kind == "String":
        raise ValueError(f"{where}: a String's range must be a set {{...}}, not {text!r}")
    if t[0] not in "([" or t[-1] not in ")]" or t[1:-1].count(",") != 1:
        raise ValueError(f"{where}: {text!r} is neither an interval (lo, hi) / [lo, hi] nor a set {{a, b}}")
    a, b = (x.strip() for x in t[1:-1].split(","))
    bound, ref = [], []
    for x, unbounded in ((a, -INF), (b, INF)):
        if _NAME.match(x) and x not in _CONST:
            bound.append(unbounded)
            ref.append(x)
        else:
            bound.append(_number(x, where))
            ref.append(None)
    lo, hi = bound
    if lo == INF or hi == -INF or (ref == [None, None] and lo > hi):
        raise ValueError(f"{where}: empty interval {text!r}")
    return Rule(lo, hi, lo_open=t[0] == "(", hi_open=t[-1] == ")", lo_ref=ref[0], hi_ref=ref[1], text=t)


# ---- specs ---------------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ParamSpec:
    name: str
    symbol: str
    default: float | int | str
    unit: str
    causality: str       # "input" or "parameter"
    description: str
    source: str
    kind: str            # "Real", "Integer" or "String"
    rule: Rule
    group: str = "model"  # "model" (a row of parameters.csv), "setting" (FMU level), or a drivetrain component


def _typed(kind: str, raw, where: str):
    if kind == "String":
        return str(raw)
    x = float(raw)
    if kind == "Integer":
        if x != int(x):
            raise ValueError(f"{where}: default {raw!r} is not an integer")
        return int(x)
    return x


def _read_csv(source) -> list[dict[str, str]]:
    """Rows of a CSV given as a path or as the name of a file of this package."""
    if isinstance(source, Path) or (isinstance(source, str) and ("/" in source or "\\" in source)):
        text = Path(source).read_text(encoding="utf-8")
    else:
        text = resources.files(__package__).joinpath(source).read_text(encoding="utf-8")
    return list(csv.DictReader(text.splitlines()))


def resolve_refs(specs: Iterable[ParamSpec], where: str = "table") -> tuple[ParamSpec, ...]:
    """Give every named bound its static value (the named variable's own bound on that side), checking that
    each named variable exists in ``specs`` and is a number."""
    specs = tuple(specs)
    by = {s.name: s for s in specs}
    out = []
    for s in specs:
        r = s.rule
        for ref in r.refs:
            if ref not in by:
                raise ValueError(f"{where}: range of '{s.name}' names '{ref}', which is not a variable")
            if by[ref].kind == "String" or by[ref].rule.refs:
                raise ValueError(f"{where}: range of '{s.name}' names '{ref}', which is not a plain number")
        if r.refs:
            lo = by[r.lo_ref].rule.lo if r.lo_ref else r.lo
            hi = by[r.hi_ref].rule.hi if r.hi_ref else r.hi
            s = _dc_replace(s, rule=_dc_replace(r, lo=lo, hi=hi))
        out.append(s)
    return tuple(out)


def load_table(source, group_column: str = "group", where: str | None = None) -> tuple[ParamSpec, ...]:
    """Specs of a self-contained table (name, <group_column>, type, range, default, unit, description;
    optional symbol, causality, source), e.g. ``turbine/parameters.csv`` with group column ``component``.
    Named bounds are resolved within each group."""
    where = where or str(source)
    specs = []
    for i, row in enumerate(_read_csv(source), start=2):
        w = f"{where} line {i} ({row.get('name')})"
        kind = row["type"].strip()
        if kind not in KINDS:
            raise ValueError(f"{w}: type {kind!r} is not one of {', '.join(KINDS)}")
        specs.append(ParamSpec(row["name"], row.get("symbol") or "", _typed(kind, row["default"], w),
                               row["unit"], row.get("causality") or "parameter", row["description"],
                               row.get("source") or "", kind, parse_range(row["range"], kind, w),
                               row[group_column]))
    out = []
    for g in dict.fromkeys(s.group for s in specs):
        out += resolve_refs([s for s in specs if s.group == g], where=f"{where} ({g})")
    return tuple(out)


def load_specs(parameters_csv=PARAMETERS_CSV, rules_csv=RULES_CSV) -> tuple[tuple[ParamSpec, ...],
                                                                            tuple[ParamSpec, ...]]:
    """(model specs, setting specs): the rows of ``parameters.csv`` with their type and range from
    ``rules.csv`` (which must hold exactly one row for each of them, group ``model``), and the settings
    (rows of group ``setting``, complete in rules.csv).  Raises ValueError on any inconsistency."""
    where = str(rules_csv)
    rules = {}
    for i, row in enumerate(_read_csv(rules_csv), start=2):
        w = f"{where} line {i} ({row.get('name')})"
        if row["name"] in rules:
            raise ValueError(f"{w}: '{row['name']}' has a second row")
        if row["group"] not in ("model", "setting"):
            raise ValueError(f"{w}: group {row['group']!r} is neither 'model' nor 'setting'")
        if row["type"] not in KINDS:
            raise ValueError(f"{w}: type {row['type']!r} is not one of {', '.join(KINDS)}")
        if row["group"] == "model" and any(row[k] for k in ("default", "unit", "description")):
            raise ValueError(f"{w}: a model row takes default, unit and description from parameters.csv")
        rules[row["name"]] = (w, row)
    specs, names = [], []
    for row in _read_csv(parameters_csv):
        name = row["name"]
        names.append(name)
        if name not in rules or rules[name][1]["group"] != "model":
            raise ValueError(f"{where}: no rule row (group model) for '{name}' of {parameters_csv}")
        w, r = rules[name]
        kind = r["type"]
        specs.append(ParamSpec(name, row["symbol"], _typed(kind, row["value"], w), row["unit"],
                               row["causality"], row["description"], row["source"], kind,
                               parse_range(r["range"], kind, w), "model"))
    extra = [n for n, (_, r) in rules.items() if r["group"] == "model" and n not in names]
    if extra:
        raise ValueError(f"{where}: rule rows for names that are not in {parameters_csv}: {', '.join(extra)}")
    settings = [ParamSpec(n, "", _typed(r["type"], r["default"], w), r["unit"], "parameter", r["description"],
                          "", r["type"], parse_range(r["range"], r["type"], w), "setting")
                for n, (w, r) in rules.items() if r["group"] == "setting"]
    every = resolve_refs(specs + settings, where=where)
    for s in every:
        if s.group == "model" and s.name.endswith(".N_b") and s.rule.hi > NB_MAX:
            raise ValueError(f"{where}: range of '{s.name}' exceeds the kernel's NB_MAX = {NB_MAX} balls")
    return tuple(s for s in every if s.group == "model"), tuple(s for s in every if s.group == "setting")


SPECS, SETTINGS = load_specs()
SPEC: dict[str, ParamSpec] = {s.name: s for s in SPECS}          # the model: parameters and inputs
NAMES: tuple[str, ...] = tuple(s.name for s in SPECS)
SETTING: dict[str, ParamSpec] = {s.name: s for s in SETTINGS}    # the FMU-level settings (n_max, solver.*)
ALL_SPEC: dict[str, ParamSpec] = {**SPEC, **SETTING}
DEFAULTS: dict[str, float | int | str] = {s.name: s.default for s in ALL_SPEC.values()}
# the unit every numeric value of the gear stage FMU is read in (read_ssv's expected_units): parameters,
# inputs and settings (an .ssv may give solver.h in ms)
EXPECTED_UNITS: dict[str, str] = {s.name: s.unit for s in ALL_SPEC.values() if s.kind != "String"}

N_MAX: float = SETTING["n_max"].default                          # largest accepted n_in by default [rpm]
SOLVER_METHODS: tuple[str, ...] = SETTING["solver.method"].rule.allowed
DEFAULT_H: float = SETTING["solver.h"].default                   # default RK4 step [s]
_CHECK_ORDER = sorted(SPECS, key=lambda s: bool(s.rule.refs))   # named bounds after the values they name


# ---- the one check -------------------------------------------------------------------------------------------
def check_spec(spec: ParamSpec, value, context: Mapping | None = None, *, label: str | None = None,
               table: Mapping[str, ParamSpec] | None = None):
    """Validate ``value`` against ``spec``; returns it typed (int, float or str) or raises ParameterError
    naming ``label`` (default: the spec's name), the value with its unit and the allowed range.  Named
    bounds come from ``context``, else from the defaults of ``table`` (default: the gear stage's specs)."""
    table = ALL_SPEC if table is None else table
    name = label or spec.name
    err = dict(unit=spec.unit, causality=spec.causality)
    r = spec.rule
    if spec.kind == "String":
        if not isinstance(value, str) or value not in r.allowed:
            raise ParameterError(name, value, r.describe(), reason="not allowed", **err)
        return value
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, r.describe() if not r.refs else "a number",
                             reason="not a number", **err) from None
    if isinstance(value, str):
        value = v
    shown = v if spec.kind == "Real" or not math.isfinite(v) or v != int(v) else int(v)
    ctx, note = None, ""
    if r.refs:
        ctx = {}
        for ref in r.refs:
            ctx[ref] = (context[ref] if context is not None and ref in context else table[ref].default)
        note = "(" + ", ".join(f"{ref} = {_fmt(ctx[ref])}" + (f" {table[ref].unit}" if table[ref].unit
                                                               not in ("", "1") else "")
                               for ref in r.refs) + ")"
    if spec.kind == "Integer":
        if not math.isfinite(v) or v != int(v):
            raise ParameterError(name, shown, "an integer, " + r.describe(ctx), reason="not an integer",
                                 note=note, **err)
        v = int(v)
    if not r.ok(v, ctx):
        raise ParameterError(name, shown, r.describe(ctx), reason="out of range" if math.isfinite(v)
                             else "not finite", note=note, **err)
    return v


def check_value(name: str, value, context: Mapping | None = None) -> float | int | str:
    """Validate one value of the gear stage FMU (a parameter, an input or a setting such as ``solver.h``)
    against its row of the tables; returns it typed or raises ParameterError, whose message names the
    variable, its value with its unit and the allowed range.  ``context`` supplies the values that bounds
    refer to (``n_max`` for ``n_in``, ``bearing1.d_b`` for ``bearing1.d_m``); missing ones are defaults."""
    spec = ALL_SPEC.get(name)
    if spec is None:
        raise ParameterError(name, value, "one of the names in parameters.csv or rules.csv",
                             reason="not a parameter")
    return check_spec(spec, value, context)


class Parameters(Mapping):
    """All parameters and input start values of the model, validated, in SI (rpm for n_in, as in Table 1).

    Read-only mapping keyed by the ``name`` column of parameters.csv: ``p["gear1.m"]``.  Build with
    ``Parameters()`` (defaults), ``Parameters({"gear1.m": 400.0})``, ``p.replace(...)`` or
    ``Parameters.from_ssv(path)``.
    """

    __slots__ = ("_v",)

    def __init__(self, values: Mapping[str, float] | None = None, **kw):
        v = {s.name: s.default for s in SPECS}
        for name, value in {**(values or {}), **kw}.items():
            if name not in SPEC:
                raise ParameterError(name, value, "one of the names in parameters.csv",
                                     reason="a setting of the FMU, not a parameter of the model"
                                     if name in SETTING else "not a parameter")
            v[name] = value
        # defaults are validated too (parameters.csv is data, not trusted code); the ranges that name
        # another variable are checked after the values they name
        for s in _CHECK_ORDER:
            v[s.name] = check_spec(s, v[s.name], v if s.rule.refs else None)
        # a rule of a combination, checked once all values are known (not per value: an FMU host sets
        # parameters one at a time, in any order)
        for j in range(1, 5):
            d_b, d_m = v[f"bearing{j}.d_b"], v[f"bearing{j}.d_m"]
            if d_m <= d_b:
                raise ParameterError(f"bearing{j}.d_m", d_m, f"greater than bearing{j}.d_b = {d_b:g} m",
                                     reason="not larger than the ball diameter", unit="m")
        self._v = v

    def __getitem__(self, name: str):
        return self._v[name]

    def __iter__(self):
        return iter(self._v)

    def __len__(self):
        return len(self._v)

    def __repr__(self):
        changed = {k: v for k, v in self._v.items() if v != SPEC[k].default}
        return f"Parameters({changed!r})"

    def __eq__(self, other):
        return isinstance(other, Parameters) and self._v == other._v

    def __hash__(self):
        return hash(tuple(self._v.items()))

    def replace(self, values: Mapping[str, float] | None = None, **kw) -> "Parameters":
        return Parameters({**self._v, **(values or {}), **kw})

    def to_dict(self) -> dict[str, float | int]:
        return dict(self._v)

    # ---- derived quantities (Eqs. 2-12 geometry) -------------------------------------------------
    @property
    def ratio(self) -> float:
        """i = z1/z2 (the speed ratio omega_2/omega_1)."""
        return self["gear1.teeth"] / self["gear2.teeth"]

    @property
    def alpha_t(self) -> float:
        return math.atan(math.tan(self["mesh.alpha_n"]) / math.cos(self["mesh.beta"]))

    def base_radius(self, gear: int) -> float:
        return (self["mesh.m_n"] * self[f"gear{gear}.teeth"] * math.cos(self.alpha_t)
                / (2.0 * math.cos(self["mesh.beta"])))

    @property
    def beta_b(self) -> float:
        return math.atan(math.tan(self["mesh.beta"]) * math.cos(self.alpha_t))

    def cage_ratio(self, j: int) -> float:
        """omega_cage / omega_shaft = r/(R + r) for bearing j (1..4)."""
        d_b, d_m, a0 = self[f"bearing{j}.d_b"], self[f"bearing{j}.d_m"], self[f"bearing{j}.alpha_0"]
        r = 0.5 * (d_m - d_b * math.cos(a0))
        R = 0.5 * (d_m + d_b * math.cos(a0))
        return r / (R + r)

    def frequencies(self, n_in: float | None = None) -> dict[str, float]:
        """Expected excitation frequencies [Hz] at input speed n_in [rpm]."""
        n = self["n_in"] if n_in is None else n_in
        f1 = n / 60.0
        f2 = f1 * self.ratio
        out = {"f1": f1, "f2": f2, "f_m": f1 * self["gear1.teeth"], "f_t": self["torque.omega"] / (2 * math.pi)}
        for j in range(1, 5):
            fs = f1 if j <= 2 else f2
            out[f"bearing{j}.f_ballpass"] = self[f"bearing{j}.N_b"] * fs * self.cage_ratio(j)
        out["f3"], out["f4"] = out["bearing1.f_ballpass"], out["bearing3.f_ballpass"]
        return out

    # ---- SSV -----------------------------------------------------------------------------------
    @classmethod
    def from_ssv(cls, path: str | Path, base: "Parameters | None" = None, *, strict: bool = True) -> "Parameters":
        """Read an SSP 1.0 ``ssv:ParameterSet``.  Every value's unit is checked against the expected unit
        (by its BaseUnit definition in the file, else by name) and converted to the model's unit.  With
        ``strict``, a name that is not a parameter is an error."""
        from .ssv import read_ssv
        values = read_ssv(path, EXPECTED_UNITS)
        out = {}
        for name, (value, unit) in values.items():
            if name not in SPEC:
                if strict:
                    raise ParameterError(name, value, "one of the names in parameters.csv",
                                         reason=f"not a parameter of the gear stage (in {Path(path).name})")
                continue
            out[name] = value
        return (base or cls()).replace(out)

    def to_ssv(self, path: str | Path, names: Iterable[str] | None = None, name: str = "hgrbs") -> Path:
        from .ssv import write_ssv
        return write_ssv(path, {n: (self[n], SPEC[n].unit, SPEC[n].kind) for n in (names or NAMES)}, name=name)
