"""Parameters: one validated, typed object in SI, built from defaults (the reconstructed Table 1 in
``parameters.csv``) or from an SSP 1.0 parameter set (.ssv).  Units are converted once, here, at the edge.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Iterable, Mapping

from .errors import ParameterError


NB_MAX = 16  # balls per bearing the compiled kernel's padded ball loop holds (see kernel.py)

INF = math.inf


@dataclass(frozen=True)
class Rule:
    """Valid range of one value: an interval (open or closed ends) or a set of allowed values."""
    lo: float = -INF
    hi: float = INF
    lo_open: bool = False
    hi_open: bool = False
    allowed: tuple | None = None

    def ok(self, v: float) -> bool:
        if not math.isfinite(v):
            return False
        if self.allowed is not None:
            return v in self.allowed
        if v < self.lo or (self.lo_open and v == self.lo):
            return False
        if v > self.hi or (self.hi_open and v == self.hi):
            return False
        return True

    def describe(self) -> str:
        if self.allowed is not None:
            return "one of {" + ", ".join(str(a) for a in self.allowed) + "}"
        lb = "(" if self.lo_open or self.lo == -INF else "["
        rb = ")" if self.hi_open or self.hi == INF else "]"
        return f"finite, in {lb}{self.lo:g}, {self.hi:g}{rb}"


POSITIVE = Rule(0.0, INF, lo_open=True)
NONNEG = Rule(0.0)
FINITE = Rule()
SWITCH = Rule(allowed=(0, 1))
RHO = Rule(0.0, 1e-3)   # eccentricity input: 0 .. 1 mm


def _rule_for(name: str) -> Rule:
    """Valid range by name (the issue's rules: finite; m, J, k, K_c, module > 0; damping >= 0; ...)."""
    leaf = name.rsplit(".", 1)[-1]
    if name in ("rho_1", "rho_2"):
        return RHO
    if name == "n_in":
        return Rule(0.0, 3000.0)   # the FMU narrows this to [0, n_max]
    if name in ("clearance_model", "mesh.base_helix"):
        return SWITCH
    if leaf == "teeth":
        return Rule(3, 10000)
    if leaf == "N_b":
        return Rule(3, NB_MAX)
    if leaf == "axial_sense":
        return Rule(allowed=(-1, 1))
    if leaf in ("m", "J", "k", "k_t", "K_c", "m_n", "b", "d_b", "d_m") or leaf.startswith("k_s"):
        return POSITIVE
    if leaf in ("c", "c_t") or leaf.startswith("c_s"):
        return NONNEG
    if leaf in ("alpha_n", "alpha_0"):
        return Rule(0.0, math.pi / 2, lo_open=True, hi_open=True)
    if leaf == "beta":
        return Rule(0.0, math.pi / 3)
    if leaf in ("f_i", "f_o"):
        return Rule(0.5, 1.0, lo_open=True)
    if leaf == "gamma_0":
        return Rule(0.0, 1e-3)
    if name in ("torque.T_r", "torque.omega", "mesh.e_r", "g"):
        return NONNEG
    return FINITE


@dataclass(frozen=True)
class ParamSpec:
    name: str
    symbol: str
    default: float | int
    unit: str
    causality: str       # "input" or "parameter"
    description: str
    source: str
    kind: str            # "Real" or "Integer"
    rule: Rule


def _is_integer(name: str) -> bool:
    leaf = name.rsplit(".", 1)[-1]
    return leaf in ("teeth", "N_b", "axial_sense") or name in ("clearance_model", "mesh.base_helix")


def _load_specs() -> tuple[ParamSpec, ...]:
    text = resources.files(__package__).joinpath("parameters.csv").read_text(encoding="utf-8")
    specs = []
    for row in csv.DictReader(text.splitlines()):
        name = row["name"]
        kind = "Integer" if _is_integer(name) else "Real"
        value = int(float(row["value"])) if kind == "Integer" else float(row["value"])
        specs.append(ParamSpec(name, row["symbol"], value, row["unit"], row["causality"],
                               row["description"], row["source"], kind, _rule_for(name)))
    return tuple(specs)


SPECS: tuple[ParamSpec, ...] = _load_specs()
SPEC: dict[str, ParamSpec] = {s.name: s for s in SPECS}
NAMES: tuple[str, ...] = tuple(s.name for s in SPECS)


def check_value(name: str, value) -> float | int:
    """Validate one value against its spec; returns it typed (int or float) or raises ParameterError."""
    spec = SPEC.get(name)
    if spec is None:
        raise ParameterError(name, value, "one of the names in parameters.csv", reason="not a parameter")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ParameterError(name, value, spec.rule.describe(), reason="not a number") from None
    if spec.kind == "Integer":
        if not math.isfinite(v) or v != int(v):
            raise ParameterError(name, value, "an integer, " + spec.rule.describe(), reason="not an integer")
        v = int(v)
    if not spec.rule.ok(v):
        raise ParameterError(name, value, spec.rule.describe())
    return v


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
            v[name] = check_value(name, value)
        for s in SPECS:   # defaults are validated too: parameters.csv is data, not trusted code
            check_value(s.name, v[s.name])
        for j in range(1, 5):
            d_b, d_m = v[f"bearing{j}.d_b"], v[f"bearing{j}.d_m"]
            if d_m <= d_b:
                raise ParameterError(f"bearing{j}.d_m", d_m, f"greater than bearing{j}.d_b = {d_b:g} m",
                                     reason="not larger than the ball diameter")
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
        values = read_ssv(path, {s.name: s.unit for s in SPECS})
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
