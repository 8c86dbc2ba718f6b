"""The turbine components' parameter tables (``parameters.csv`` beside this module: component, name, type,
range, default, unit, description), read and checked by the same spec and rule code as the gear stage's
(hgrbs.params).  Their defaults are a generic 1.5 MW, 70 m rotor turbine that the library's own studies use;
the reference turbine of ``ssp/Drivetrain`` is ``ssp/Drivetrain/turbine.yaml``'s, set by hgrbs_tools.systems.ssp."""
from __future__ import annotations

import functools
from pathlib import Path

from ..params import ParameterError, ParamSpec, Parameters, check_spec, load_table



TURBINE_CSV = Path(__file__).with_name("parameters.csv")
COMPONENTS = ("Wind", "Rotor", "Generator")


def _tables(source=TURBINE_CSV) -> dict[str, tuple[ParamSpec, ...]]:
    specs = load_table(source, group_column="component")
    unknown = sorted({s.group for s in specs} - set(COMPONENTS))
    if unknown:
        raise ValueError(f"{source}: unknown component(s) {', '.join(unknown)}")
    return {c: tuple(s for s in specs if s.group == c) for c in COMPONENTS}


_TABLES = _tables()
WIND_PARAMS: tuple[ParamSpec, ...] = _TABLES["Wind"]
ROTOR_PARAMS: tuple[ParamSpec, ...] = _TABLES["Rotor"]
GENERATOR_PARAMS: tuple[ParamSpec, ...] = _TABLES["Generator"]

# names that left a table, with where their value lives now (a clear error rather than a silent ignore)
_MOVED = {("Wind", "TI"): "i_ref: the IEC 61400-1 normal turbulence model's reference intensity "
                           "(sigma_1 = i_ref (0.75 v_mean + 5.6))",
          ("Wind", "L_u"): "z_hub: the Kaimal length is IEC 61400-1's 8.1 * 0.7 min(z_hub, 60 m)",
          ("Rotor", "ratio_gs"): "the gear stage's z1/z2 (gear1.teeth / gear2.teeth of hgrbs.Parameters), "
                                 "passed as stage=Parameters(...)",
          ("Rotor", "J_hs"): "the gear stage's inertias (HelicalGearStageDrivetrain input.J: the upstream stages, "
                             "load.J: the generator rotor); the rotor keeps none of the gearbox side"}


def check_params(table, values: dict | None, component: str) -> dict:
    """Defaults overridden by ``values``, each validated by the one rule check of hgrbs.params
    (ParameterError names ``Component.variable``, its value with its unit and the allowed range)."""
    known = {p.name: p for p in table}
    out = {p.name: p.default for p in table}
    for k, v in (values or {}).items():
        if k not in known:
            moved = _MOVED.get((component, k))
            raise ParameterError(f"{component}.{k}", v, moved or "one of " + ", ".join(known),
                                 reason="not a parameter" + (" any more" if moved else ""))
        out[k] = v
    for k, p in known.items():
        out[k] = check_spec(p, out[k], out, label=f"{component}.{k}", table=known)
    return out


@functools.lru_cache(maxsize=None)
def _reference_ratio() -> float:
    return Parameters().ratio


def stage_ratio(stage: Parameters | dict | None = None) -> float:
    """The gear stage's speed ratio z1/z2: of ``stage`` (a Parameters, or a dict of overrides of the
    reference parameters), default the reference gear stage's."""
    if stage is None:
        return _reference_ratio()
    return (stage if isinstance(stage, Parameters) else Parameters(stage)).ratio
