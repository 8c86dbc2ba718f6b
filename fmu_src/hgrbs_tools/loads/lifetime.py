"""Loads to life over a set of load cases (``hgrbs life``): read recorded runs or a design-load-case netCDF,
count cycles (the ``rainflow`` package, ASTM E1049-85), damage-equivalent loads, the bearing and gear damage
of each case (``hgrbs.life``), and a lifetime from the cases weighted by the IEC 61400-1 wind distribution
of the turbine class.  The input contract is docs/life.md's; the figures are ``life_figures``.

Why the counting is the ``rainflow`` package and not ``fatpack``: the independent check the project uses,
NREL's ``pCrunch``, counts with ``fatpack``; counting with the other library keeps the check independent.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hgrbs import life
from hgrbs.life import LifeInputError

# ---- IEC 61400-1 wind conditions and the design lifetime: hgrbs.turbine.iec61400; the turbine's range: turbine.yaml
from hgrbs.errors import ParameterError
from hgrbs.turbine.iec61400 import DESIGN_YEARS, V_REF, rayleigh, weibull_cdf  # noqa: F401  (weibull_cdf: the CLI's check)
from hgrbs_tools.turbine.definition import read_turbine

HOURS_PER_YEAR = 8766.0             # 365.25 days
AVAILABILITY = 1.0
"""Fraction of the hours with the wind between cut-in and cut-out that the turbine produces (``--availability``).
1.0 by default: the conservative choice for fatigue, since the hours the turbine is idle or parked are counted
as no damage (a parked turbine's loads are another DLC, 6.4, which the set does not run); 0.97, the value
commonly quoted for a land-based turbine's energy, would make the damage 3 % smaller without a load case that
shows it."""
V_CUT_IN, V_CUT_OUT = (float(read_turbine()[k]) for k in ("cut_in", "cut_out"))   # [m/s] turbine.yaml's

# ---- IEC 61400-4 requirements the table compares against ---------------------------------------------------
REQUIREMENTS = {
    "S_H": 1.25,     # IEC 61400-4:2012, minimum safety factor for pitting (fatigue, ISO 6336-2 with Miner)
    "S_F": 1.56,     # IEC 61400-4:2012, minimum safety factor for tooth-root bending (fatigue)
    "damage": 1.0,   # IEC 61400-4:2012: the bearing rating life reaches the design lifetime: the Miner sum of
                     # L10 over the design life's operating hours <= 1, i.e. L10h >= those hours
}

DEL_EXPONENTS = (3.0, 4.0, 10.0)
"""Woehler exponents of the DELs: 3 (ball bearings, ISO 281's life exponent), 4 (welded/forged steel,
shafts), 10 (cast iron and the flat curves of gear steels; ISO 6336-6 root 8.7, flank 13.2)."""
DEL_F_EQ = 1.0          # [Hz] the DEL is the 1 Hz equivalent: N_eq = 1 cycle per second of the history

# ---- how far a set of cases can be trusted (IEC 61400-1:2019 7.5.3, DLC 1.2) ------------------------------
TRUST_BIN_WIDTH = 2.0       # [m/s] the bins of DLC 1.2 are at most 2 m/s wide, cut-in to cut-out (7.5.3)
TRUST_SEEDS = 6             # at least six 10-min realisations per bin (7.5.3, the fatigue loads)
TRUST_RECORD = 600.0        # [s] the 10-min record of the normal turbulence model


def trust(cases, v_in: float = V_CUT_IN, v_out: float = V_CUT_OUT, bin_width: float = TRUST_BIN_WIDTH,
          seeds: int = TRUST_SEEDS, record: float = TRUST_RECORD) -> list[str]:
    """Why a lifetime from these cases is only indicative (empty: a set IEC 61400-1's DLC 1.2 accepts):
    the wind speeds leave a gap wider than one bin (``bin_width``) between cut-in and cut-out (the ends
    count half a bin); a bin has fewer than ``seeds`` cases (turbulence seeds); a record (as read, before
    ``--t-skip``) is shorter than ``record`` s."""
    why = []
    ws = np.unique([float(c.wind_speed) for c in cases])
    if ws.size:
        gaps = [(v_in, ws[0], 2 * (ws[0] - v_in))] + [(a, b, b - a) for a, b in zip(ws[:-1], ws[1:])] \
            + [(ws[-1], v_out, 2 * (v_out - ws[-1]))]
        wide = [(a, b) for a, b, g in gaps if g > bin_width + 1e-9]
        if wide:
            why.append(f"the bins do not cover cut-in {v_in:g} to cut-out {v_out:g} m/s in {bin_width:g} m/s bins "
                       f"(IEC 61400-1 DLC 1.2): wind speeds {', '.join(f'{v:g}' for v in ws)} m/s leave "
                       + ", ".join(f"{a:g}-{b:g}" for a, b in wide) + " m/s")
    few = [(v, sum(1 for c in cases if float(c.wind_speed) == v)) for v in ws]
    few = [(v, n) for v, n in few if n < seeds]
    if few:
        why.append(f"fewer than {seeds} seeds a bin (IEC 61400-1 DLC 1.2): "
                   + ", ".join(f"{v:g} m/s {n}" for v, n in few))
    short = [(c.name, c.extra.get("record", float(c.t[-1] - c.t[0]))) for c in cases]
    short = [(n, d) for n, d in short if d < record - 1e-6]
    if short:
        why.append(f"records shorter than {record:g} s: " + ", ".join(f"{n} {d:g} s" for n, d in short[:6])
                   + (f" and {len(short) - 6} more" if len(short) > 6 else ""))
    return why


def class_weibull(turbine_class: str) -> tuple[float, float]:
    """(k, C) of the Rayleigh distribution of an IEC 61400-1 class (I, II, III)."""
    if turbine_class not in V_REF:
        raise ParameterError("turbine class", turbine_class, "I, II or III (IEC 61400-1 Table 1)")
    return rayleigh(V_REF[turbine_class])


def bin_probabilities(wind_speeds, k: float, C: float, v_in: float = V_CUT_IN, v_out: float = V_CUT_OUT):
    """Probability of each case's wind-speed bin: the bins meet halfway between the (sorted, distinct)
    wind speeds of the cases, the first starts at cut-in and the last ends at cut-out.  Returns
    (speeds, edges, probabilities)."""
    ws = np.unique(np.asarray(wind_speeds, float))
    if ws.size == 0 or ws[0] < v_in or ws[-1] > v_out:
        raise LifeInputError("wind speeds of the cases", ws.tolist(), f"within cut-in {v_in} .. cut-out {v_out} m/s")
    edges = np.concatenate([[v_in], 0.5 * (ws[1:] + ws[:-1]), [v_out]])
    cdf = weibull_cdf(edges, k, C)
    return ws, edges, np.diff(cdf)


# ---- cases -------------------------------------------------------------------------------------------
@dataclass
class Case:
    """One load case: its samples t [s], the channels (FMU output names, SI), the input speed n_in [rpm]
    (number or array over t), its wind speed [m/s] and its weight inside its wind-speed bin."""
    name: str
    t: np.ndarray
    signals: dict
    n_in: object
    wind_speed: float
    params: object = None
    weight: float = 1.0
    extra: dict = field(default_factory=dict)


def _params_from_attrs(attrs):
    from hgrbs import Parameters
    vals = {k[len("param."):]: float(v) for k, v in attrs.items() if str(k).startswith("param.")}
    return Parameters(vals) if vals else Parameters()


def read_cases(paths, wind_speeds=None, t_skip: float = 0.0) -> list[Case]:
    """Cases from files (docs/life.md's contract): a recorded run (.nc of ``hgrbs simulate``, or .csv with a
    'time' column) is one case; a DLC netCDF (dims case x time, a 'wind_speed' variable over case) is one
    case per entry.  wind_speeds: one per single-run file when the file carries no 'wind_speed' attribute.
    t_skip: the start-up transient left out of every case [s]."""
    paths = [Path(p) for p in paths]
    if wind_speeds is not None and len(wind_speeds) != len(paths):
        raise LifeInputError("--wind", list(wind_speeds), f"one wind speed per file ({len(paths)} files)")
    cases: list[Case] = []
    for i, path in enumerate(paths):
        if not path.exists():
            raise FileNotFoundError(f"hgrbs life: no such file: {path}")
        ws = None if wind_speeds is None else float(wind_speeds[i])
        if path.suffix == ".csv":
            cases.append(_read_csv(path, ws))
        elif path.suffix in (".nc", ".nc4", ".h5"):
            cases.extend(_read_nc(path, ws))
        else:
            raise LifeInputError("FILE", str(path), "a .nc or .csv file (docs/life.md)", reason="unknown format")
    for c in cases:
        c.extra.setdefault("record", float(c.t[-1] - c.t[0]))      # as recorded (trust(): the 10-min record)
        if t_skip > 0:
            keep = c.t >= c.t[0] + t_skip - 1e-12
            if keep.sum() < 2:
                raise LifeInputError("--t-skip", t_skip, f"shorter than case {c.name} ({c.t[-1] - c.t[0]:g} s)")
            c.t = c.t[keep]
            c.signals = {k: np.asarray(v)[keep] for k, v in c.signals.items()}
            if np.ndim(c.n_in):
                c.n_in = np.asarray(c.n_in)[keep]
            if c.extra.pop("online", None) is not None:          # its sums cover the whole record
                c.extra["online_dropped"] = f"--t-skip {t_skip:g} s cut the record the FMU's sums cover"
    return cases


def _read_csv(path: Path, ws) -> Case:
    from hgrbs import Parameters
    with open(path) as fh:
        names = fh.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if names[0] != "time":
        raise LifeInputError(f"{path.name}: first column", names[0], "'time' [s]")
    sig = {n: data[:, k] for k, n in enumerate(names) if k > 0}
    if "n_in" not in sig:
        raise LifeInputError(f"{path.name}: channel", "n_in", "a column 'n_in' [rpm] in a CSV history",
                             reason="missing: the revolutions need the speed")
    if ws is None:
        raise LifeInputError(f"{path.name}: wind speed", None, "given with --wind for a CSV file")
    return Case(path.stem, data[:, 0], sig, sig["n_in"], ws, Parameters())


def _read_nc(path: Path, ws, group: str | None = None) -> list[Case]:
    import xarray as xr
    with xr.open_dataset(path, engine="h5netcdf", group=group) as ds:
        ds = ds.load()
    units = {n: str(ds[n].attrs.get("units", "")) for n in ds.data_vars}
    params = _params_from_attrs(ds.attrs)
    if "time" not in ds.coords:
        raise LifeInputError(f"{path.name}: coordinate", "time", "a 'time' coordinate [s]", reason="missing")
    t = np.asarray(ds["time"].values, float)
    if "case" in ds.dims:
        if "wind_speed" not in ds:
            raise LifeInputError(f"{path.name}: variable", "wind_speed", "a 'wind_speed' [m/s] over 'case'",
                                 reason="missing in a DLC netCDF")
        out = []
        for c in range(ds.sizes["case"]):
            sub = ds.isel(case=c)
            sig = {n: np.asarray(sub[n].values, float) for n in sub.data_vars if sub[n].dims == ("time",)}
            n_in = sig.get("n_in", float(sub["input.n_in"]) if "input.n_in" in sub else None)
            if n_in is None:
                raise LifeInputError(f"{path.name}: case {c}: channel", "n_in",
                                     "a variable 'n_in' (case, time) or 'input.n_in' (case) [rpm]", reason="missing")
            w = float(sub["weight"]) if "weight" in sub else 1.0
            name = str(sub["case_name"].values) if "case_name" in sub else f"{path.stem}[{c}]"
            if "status" in sub and int(sub["status"]) != 1 and group is not None:
                continue                  # a failed extreme case (NaN history): reported by hgrbs dlc, not read
            extra = {"units": units}
            if "online_damage" in sub and "damage" in sub.coords:
                # the FMU's sums over the record (hgrbs dlc): the gears per engagement peak come from them
                extra["online"] = {str(n): float(v) for n, v in zip(sub["damage"].values, sub["online_damage"].values)}
            out.append(Case(name, t, sig, n_in, float(sub["wind_speed"]), params, w, extra=extra))
        return out
    sig = {n: np.asarray(ds[n].values, float) for n in ds.data_vars if ds[n].dims == ("time",)}
    if "n_in" in sig:
        n_in = sig["n_in"]
    elif "input.n_in" in ds.attrs:
        n_in = float(ds.attrs["input.n_in"])
    else:
        raise LifeInputError(f"{path.name}: channel", "n_in", "a variable 'n_in' or the attribute 'input.n_in' [rpm]",
                             reason="missing")
    if ws is None:
        if "wind_speed" not in ds.attrs:
            raise LifeInputError(f"{path.name}: wind speed", None, "an attribute 'wind_speed' [m/s] or --wind")
        ws = float(ds.attrs["wind_speed"])
    return [Case(path.stem, t, sig, n_in, ws, params, extra={"units": units})]


def read_extreme_cases(paths, t_skip: float = 0.0) -> list[Case]:
    """The extreme cases of DLC netCDFs (their group ``extreme``, e.g. the EOG; docs/dlc.md), finished ones
    only, with ``t_skip`` left out as for the fatigue cases; a file without the group gives none.  They enter
    the extreme-load table and the static safety S0, never the lifetime."""
    out = []
    for path in map(Path, paths):
        if path.suffix not in (".nc", ".nc4", ".h5"):
            continue
        try:
            cases = _read_nc(path, None, group="extreme")
        except (OSError, KeyError, ValueError):
            continue                                   # no such group: a recorded run or a fatigue-only file
        for c in cases:
            c.extra["group"] = "extreme"
            if t_skip > 0:
                keep = c.t >= c.t[0] + t_skip - 1e-12
                c.t = c.t[keep]
                c.signals = {k: np.asarray(v)[keep] for k, v in c.signals.items()}
                if np.ndim(c.n_in):
                    c.n_in = np.asarray(c.n_in)[keep]
        out.extend(cases)
    return out


# ---- cycle counting and DELs ---------------------------------------------------------------------------
def rainflow_counts(x) -> tuple[np.ndarray, np.ndarray]:
    """(ranges, counts) of the history x by the rainflow method (ASTM E1049-85, the ``rainflow`` package):
    the residue's half cycles count 0.5."""
    import rainflow
    rc = rainflow.count_cycles(np.asarray(x, float))
    if not rc:
        return np.zeros(0), np.zeros(0)
    r, n = np.array(rc, float).T
    return r, n


def rainflow_matrix_cycles(x):
    """(range, mean, count) of every cycle and half cycle (``rainflow.extract_cycles``)."""
    import rainflow
    cy = np.array([(r, m, c) for r, m, c, _i0, _i1 in rainflow.extract_cycles(np.asarray(x, float))], float)
    return cy.reshape(-1, 3)


def damage_equivalent_load(x, m: float, duration: float, f_eq: float = DEL_F_EQ) -> float:
    """DEL = (sum_i n_i S_i^m / N_eq)^(1/m), N_eq = f_eq * duration: the constant range that, applied N_eq
    times, does the damage of the history on a Woehler curve of exponent m."""
    if not m > 0:
        raise LifeInputError("Woehler exponent m", m, "> 0")
    if not duration > 0:
        raise LifeInputError("duration", duration, "> 0 s")
    r, n = rainflow_counts(x)
    return float((np.sum(n * r ** m) / (f_eq * duration)) ** (1.0 / m))


def del_channels(case: Case) -> dict[str, np.ndarray]:
    """The histories whose DELs are reported: the two shaft torques, the mesh force, each bearing's radial
    load sqrt(F_x^2 + F_y^2) and axial load F_z."""
    s = case.signals
    out = {}
    for n in ("shaft1.T", "shaft2.T", "mesh.F"):
        if n in s:
            out[n] = np.asarray(s[n], float)
    for j in range(1, 5):
        b = f"bearing{j}."
        if b + "F_x" in s and b + "F_y" in s:
            out[b + "F_r"] = np.hypot(s[b + "F_x"], s[b + "F_y"])
        if b + "F_z" in s:
            out[b + "F_z"] = np.asarray(s[b + "F_z"], float)
    return out


# ---- per case and over the lifetime ----------------------------------------------------------------------
COMPONENTS = ("bearing1", "bearing2", "bearing3", "bearing4", "gear1", "gear2")


def case_damage(case: Case, lubrication: life.Lubrication | None = None) -> dict:
    """Damage of every component in one case (hgrbs.life.history_damage), the modified bearing life and the
    largest static load (``life.bearing_extras``), the gears' damage counted per engagement peak (when the
    history resolves the mesh period; else the reason) and the case's DELs."""
    from hgrbs import Parameters
    p = case.params if case.params is not None else Parameters()
    d = life.history_damage(p, case.t, case.signals, case.n_in)
    dur = d["duration"]
    extras = life.bearing_extras(p, case.t, case.signals, case.n_in, lubrication)
    for j in range(1, 5):
        e = extras[f"bearing{j}"]
        d[f"bearing{j}"].update(damage_nm=e["damage"], C0=e["C0"], C_u=e["C_u"], e_C=e["e_C"], nu=e["nu"],
                                kappa=e["kappa"], a_ISO=e["a_ISO"], share_kappa_below_0_1=e["share_kappa_below_0_1"],
                                P0_max=e["P0_max"], P0_time=float(case.t[e["P0_index"]]))
    d["engagements"] = _engagements(case, p)
    d["DEL"] = {n: {m: damage_equivalent_load(x, m, dur) for m in DEL_EXPONENTS}
                for n, x in del_channels(case).items()}
    return d


PEAK_SOURCES = {"online": "the FMU's count at every internal step", "history": "the recorded histories"}
ONLINE_PEAKS = ("gear1.damage_F_peaks", "gear1.damage_H_peaks", "gear2.damage_F_peaks", "gear2.damage_H_peaks",
                "mesh.engagements", "mesh.coarse_steps")


def _engagements(case: Case, p) -> dict:
    """The gears' damage of one case counted per engagement peak: the FMU's own sums over the record
    (``case.extra['online']``, the mesh force at every internal step: ``hgrbs.life_online``) when the record
    carries them and no internal step was too coarse for the mesh period; else the history's peaks
    (``life.engagement_peaks``, which needs life.MIN_SAMPLES_PER_MESH_PERIOD samples a period); else the reason
    neither could.  Per gear: damage_F, damage_H, cycles (engagements / z); the source and the engagements."""
    z = (int(p["gear1.teeth"]), int(p["gear2.teeth"]))
    on = case.extra.get("online") or {}
    why_online = case.extra.get("online_dropped", "the record carries no online sums (a run without hgrbs dlc)")
    if all(n in on for n in ONLINE_PEAKS):
        if on["mesh.coarse_steps"] == 0:
            n = on["mesh.engagements"]
            return {"engagements": n, "source": "online",
                    **{f"gear{k}": {"damage_F": on[f"gear{k}.damage_F_peaks"], "damage_H": on[f"gear{k}.damage_H_peaks"],
                                    "cycles": n / z[k - 1]} for k in (1, 2)}}
        why_online = f"{on['mesh.coarse_steps']:.0f} internal steps longer than a quarter mesh period"
    try:
        pk = life.engagement_peaks(case.t, case.signals["mesh.F"], case.n_in, z[0])
    except LifeInputError as exc:
        return {"unresolved": f"{exc}; online: {why_online}"}
    g = life.gear_damage_peaks(pk["peaks"], life.gear_factors(p))
    return {"engagements": g["engagements"], "source": "history", "samples_per_period": pk["samples_per_period"],
            **{f"gear{k + 1}": {"damage_F": g["damage_F"][k], "damage_H": g["damage_H"][k], "cycles": g["cycles"][k],
                                "sigma_H_max": g["sigma_H_max"][k], "sigma_F_max": g["sigma_F_max"][k]}
               for k in range(2)}}


@dataclass
class Lifetime:
    cases: list
    per_case: list
    hours: np.ndarray              # operating hours of each case over the design life
    speeds: np.ndarray
    edges: np.ndarray
    probabilities: np.ndarray
    k: float
    C: float
    availability: float
    years: float
    table: dict                    # component -> values
    indicative: list = field(default_factory=list)   # why the verdicts are only indicative (trust())
    extreme_cases: list = field(default_factory=list)  # the extreme group's cases (S0, the extreme-load table)
    extreme_per_case: list = field(default_factory=list)
    lubrication: object = None

    def rows(self):
        return self.table


AEP_CHANNEL = "Generator.P_el"            # the DLC file's electrical power [W] (hgrbs_tools.loads.dlc)
RATED_POWER = float(read_turbine()["rated_power"])   # [W] turbine.yaml's, for the capacity factor


def lifetime(cases: list[Case], k: float, C: float, availability: float = AVAILABILITY,
             years: float = DESIGN_YEARS, v_in: float = V_CUT_IN, v_out: float = V_CUT_OUT,
             lubrication: life.Lubrication | None = None, extreme_cases=(), per_case=None) -> Lifetime:
    """Weight the cases by the wind distribution over the design life: each wind-speed bin's hours,
    years * 8766 h * availability * P(bin), shared among its cases by their weights; a case's damage per
    hour times its hours, summed, is the lifetime damage.  Per component: lifetime damage D (1 = the rating
    life or the S-N curve consumed), L10h = operating hours / D (bearings), S_H, S_F = D^(-1/p) over the
    design life (gears).  Besides: per bearing the modified life L_nm (``lubrication``: the stated oil,
    temperature and cleanliness, ``life.Lubrication()``'s defaults), the static safety S0 = C0 / P0max over
    the fatigue and the ``extreme_cases``, and for a bearing that fails the C it would need; per gear the
    damage counted per engagement peak (None where a case's history does not resolve the mesh period).
    ``per_case``: the cases' own damages (``case_damage``) when already computed (``sensitivity``)."""
    lubrication = lubrication or life.Lubrication()
    if not cases:
        raise LifeInputError("cases", 0, "at least one load case")
    if not (0 < availability <= 1):
        raise LifeInputError("availability", availability, "(0, 1]")
    if not years > 0:
        raise LifeInputError("design life", years, "> 0 years")
    speeds, edges, prob = bin_probabilities([c.wind_speed for c in cases], k, C, v_in, v_out)
    if per_case is None:
        per_case = [case_damage(c, lubrication) for c in cases]
    extreme_cases = list(extreme_cases)
    extreme_per_case = [_static_of(c) for c in extreme_cases]
    hours = np.zeros(len(cases))
    for b, v in enumerate(speeds):
        idx = [i for i, c in enumerate(cases) if c.wind_speed == v]
        w = np.array([cases[i].weight for i in idx], float)
        if np.any(w <= 0):
            raise LifeInputError("case weight", w.tolist(), "> 0")
        for i, wi in zip(idx, w / w.sum()):
            hours[i] = years * HOURS_PER_YEAR * availability * prob[b] * wi
    op_hours = float(hours.sum())
    mat = life.GearMaterial()
    table = {}
    for comp in COMPONENTS:
        if comp.startswith("bearing"):
            D = sum(h / (pc["duration"] / 3600.0) * pc[comp]["damage"] for h, pc in zip(hours, per_case))
            Db = sum(h / (pc["duration"] / 3600.0) * pc[comp]["damage_balls"] for h, pc in zip(hours, per_case))
            Dnm = sum(h / (pc["duration"] / 3600.0) * pc[comp]["damage_nm"] for h, pc in zip(hours, per_case))
            first = per_case[0][comp]
            table[comp] = dict(damage=D, damage_balls=Db, L10h=op_hours / D if D > 0 else math.inf,
                               L10h_balls=op_hours / Db if Db > 0 else math.inf, C=first["C"],
                               per_case=[h / (pc["duration"] / 3600.0) * pc[comp]["damage"]
                                         for h, pc in zip(hours, per_case)],
                               damage_nm=Dnm, Lnmh=op_hours / Dnm if Dnm > 0 else math.inf,
                               a_ISO=D / Dnm if Dnm > 0 else life.A_ISO_MAX,
                               C0=first["C0"], C_u=first["C_u"], e_C=first["e_C"], nu=first["nu"],
                               kappa=_rev_mean([pc[comp]["kappa"] for pc in per_case],
                                               [h / pc["duration"] * pc[comp]["revolutions"] for h, pc in zip(hours, per_case)]),
                               share_kappa_below_0_1=_rev_mean([pc[comp]["share_kappa_below_0_1"] for pc in per_case],
                                                               [h / pc["duration"] * pc[comp]["revolutions"]
                                                                for h, pc in zip(hours, per_case)]),
                               C_required_L10=life.required_capacity(first["C"], D) if D > 1 else None,
                               C_required_Lnm=life.required_capacity(first["C"], Dnm) if Dnm > 1 else None)
            # the static safety over every case, the fatigue set's and the extremes'
            P0 = [(pc[comp]["P0_max"], c.name, pc[comp]["P0_time"]) for c, pc in zip(cases, per_case)]
            P0 += [(ec[comp]["P0_max"], c.name, ec[comp]["P0_time"]) for c, ec in zip(extreme_cases, extreme_per_case)]
            P0max, P0case, P0time = max(P0)
            table[comp].update(P0_max=P0max, P0_case=P0case, P0_time=P0time,
                               S0=first["C0"] / P0max if P0max > 0 else math.inf)
        else:
            DF = sum(h / (pc["duration"] / 3600.0) * pc[comp]["damage_F"] for h, pc in zip(hours, per_case))
            DH = sum(h / (pc["duration"] / 3600.0) * pc[comp]["damage_H"] for h, pc in zip(hours, per_case))
            table[comp] = dict(damage_F=DF, damage_H=DH,
                               S_F=DF ** (-1 / mat.p_F) if DF > 0 else math.inf,
                               S_H=DH ** (-1 / mat.p_H) if DH > 0 else math.inf,
                               per_case_F=[h / (pc["duration"] / 3600.0) * pc[comp]["damage_F"]
                                           for h, pc in zip(hours, per_case)],
                               per_case_H=[h / (pc["duration"] / 3600.0) * pc[comp]["damage_H"]
                                           for h, pc in zip(hours, per_case)])
            # counted per engagement peak: only when every case's history resolves the mesh period
            if all("unresolved" not in pc["engagements"] for pc in per_case):
                eF = sum(h / (pc["duration"] / 3600.0) * pc["engagements"][comp]["damage_F"] for h, pc in zip(hours, per_case))
                eH = sum(h / (pc["duration"] / 3600.0) * pc["engagements"][comp]["damage_H"] for h, pc in zip(hours, per_case))
                cyc = sum(h / (pc["duration"] / 3600.0) * pc["engagements"][comp]["cycles"] for h, pc in zip(hours, per_case))
                src = sorted({pc["engagements"]["source"] for pc in per_case})
                table[comp].update(peaks_damage_F=eF, peaks_damage_H=eH, peaks_cycles=cyc,
                                   peaks_S_F=eF ** (-1 / mat.p_F) if eF > 0 else math.inf,
                                   peaks_S_H=eH ** (-1 / mat.p_H) if eH > 0 else math.inf, peaks_unresolved=None,
                                   peaks_source=" and ".join(PEAK_SOURCES[x] for x in src))
            else:
                why = next(pc["engagements"]["unresolved"] for c, pc in zip(cases, per_case)
                           if "unresolved" in pc["engagements"])
                bad = [c.name for c, pc in zip(cases, per_case) if "unresolved" in pc["engagements"]]
                table[comp].update(peaks_damage_F=None, peaks_damage_H=None, peaks_cycles=None, peaks_S_F=None,
                                   peaks_S_H=None, peaks_source=None, peaks_unresolved=f"{len(bad)} of {len(cases)} cases "
                                   f"({', '.join(bad[:3])}{' ...' if len(bad) > 3 else ''}): {why}")
    table["operating_hours"] = op_hours
    # the annual energy: each case's mean electrical power over its share of the hours, per year (None when a
    # case carries no AEP_CHANNEL: recorded stage runs without the turbine)
    if all(AEP_CHANNEL in c.signals for c in cases):
        aep = sum(h * float(np.mean(c.signals[AEP_CHANNEL])) for h, c in zip(hours, cases)) / years   # [Wh]
        table["aep"] = aep
        table["capacity_factor"] = aep / (RATED_POWER * HOURS_PER_YEAR)
    else:
        table["aep"] = table["capacity_factor"] = None
    return Lifetime(cases, per_case, hours, speeds, edges, prob, k, C, availability, years, table,
                    trust(cases, v_in, v_out), extreme_cases, extreme_per_case, lubrication)


SENSITIVITY_SITES = (("IEC class I (V_ave 10 m/s, Rayleigh)", 2.0, 10.0),
                     ("IEC class III (V_ave 7.5 m/s, Rayleigh)", 2.0, 7.5),
                     ("V_ave 8.5 m/s, Weibull k 1.8", 1.8, 8.5),
                     ("V_ave 8.5 m/s, Weibull k 2.5", 2.5, 8.5))
"""[1] The sites the answer's sensitivity is shown at (label, Weibull k, mean wind speed V_ave): the other IEC
classes' Rayleigh distributions and the class II mean with a broader and a narrower Weibull."""
SENSITIVITY_AVAILABILITY = 0.97
"""[1] The availability the sensitivity shows beside the set's (the value often quoted for a land-based turbine)."""


def sensitivity(lt: Lifetime) -> list[dict]:
    """The answer at other sites and another availability, from the same cases' damages (no recount): a row per
    variant (the set's own first), with its Weibull k, C, availability, operating hours, per bearing the L10h
    and the lifetime damage, per gear the S_F and S_H (time-averaged, then per engagement peak).  The availability scales every damage and the hours
    alike (L10h unchanged, the requirement's hours move with it); a site moves the bins' hours."""
    variants = [("as set", lt.k, lt.C, lt.availability),
                (f"availability {SENSITIVITY_AVAILABILITY:g}", lt.k, lt.C, SENSITIVITY_AVAILABILITY)]
    for label, k, v_ave in SENSITIVITY_SITES:
        variants.append((label, k, v_ave / math.gamma(1.0 + 1.0 / k), lt.availability))
    rows = []
    for label, k, C, avail in variants:
        x = lt if (k, C, avail) == (lt.k, lt.C, lt.availability) else lifetime(
            lt.cases, k, C, avail, lt.years, lubrication=lt.lubrication, extreme_cases=lt.extreme_cases,
            per_case=lt.per_case)
        t = x.table
        row = {"variant": label, "k": k, "C": C, "availability": avail, "operating_hours": t["operating_hours"]}
        for j in range(1, 5):
            row[f"bearing{j}_damage"] = t[f"bearing{j}"]["damage"]
            row[f"bearing{j}_L10h"] = t[f"bearing{j}"]["L10h"]
        for g in (1, 2):
            row[f"gear{g}_S_F"] = t[f"gear{g}"]["S_F"]
            row[f"gear{g}_S_H"] = t[f"gear{g}"]["S_H"]
        for g in (1, 2):                      # counted per engagement peak (None where a case has no count)
            row[f"gear{g}_S_F_peaks"] = t[f"gear{g}"]["peaks_S_F"]
            row[f"gear{g}_S_H_peaks"] = t[f"gear{g}"]["peaks_S_H"]
        rows.append(row)
    return rows


def _rev_mean(values, weights) -> float:
    w = np.asarray(weights, float)
    return float(np.sum(w * np.asarray(values, float)) / w.sum()) if w.sum() > 0 else math.nan


def _static_of(case: Case) -> dict:
    """The largest static equivalent load P0 of each bearing in an extreme case, with its time."""
    from hgrbs import Parameters
    p = case.params if case.params is not None else Parameters()
    out = {}
    for j in range(4):
        geo = life.BearingGeometry.of(p, j)
        b = f"bearing{j + 1}."
        P0 = life.static_equivalent_load(np.hypot(case.signals[b + "F_x"], case.signals[b + "F_y"]),
                                         case.signals[b + "F_z"], geo.alpha_0)
        i = int(np.argmax(P0))
        out[f"bearing{j + 1}"] = {"P0_max": float(P0[i]), "P0_time": float(case.t[i])}
    return out


def load_duration(cases: list[Case], hours, channel: str = "shaft1.T", bins: int = 40):
    """Load duration distribution of the input torque (ISO 6336-6 / IEC 61400-4 style): over the design life,
    the hours and the input-shaft revolutions spent in each torque bin.  Returns (edges [N.m], hours, revs)."""
    allv = np.concatenate([np.asarray(c.signals[channel], float) for c in cases])
    lo, hi = min(0.0, float(allv.min())), float(allv.max())
    edges = np.linspace(lo, hi if hi > lo else lo + 1.0, bins + 1)     # np.histogram's last bin holds its edge
    h_bin = np.zeros(bins)
    r_bin = np.zeros(bins)
    for c, h in zip(cases, hours):
        dt = life.interval_weights(c.t)
        x = np.asarray(c.signals[channel], float)
        n = np.broadcast_to(np.asarray(c.n_in, float), c.t.shape)
        n = np.concatenate([[n[0]], n[:-1]])             # an interval's speed: its start sample's (history_damage)
        scale = h / (c.t[-1] - c.t[0]) * 3600.0          # seconds of life per second of the case
        h_bin += np.histogram(x, edges, weights=dt * scale / 3600.0)[0]
        r_bin += np.histogram(x, edges, weights=dt * n / 60.0 * scale)[0]
    return edges, h_bin, r_bin


def format_table(lt: Lifetime) -> str:
    """The lifetime table in Markdown: per component the lifetime damage, L10h or S_F/S_H, and the
    requirement with its pass/fail."""
    t = lt.table
    req = REQUIREMENTS
    ind = " (indicative)" if lt.indicative else ""
    yes, no = "yes" + ind, "NO" + ind
    lines = [f"Design life {lt.years:g} years, availability {lt.availability:g}, Weibull k = {lt.k:g}, "
             f"C = {lt.C:.3f} m/s: {t['operating_hours']:.0f} operating hours from {len(lt.cases)} cases." +
             ("" if t.get("aep") is None else
              f" Annual energy (the cases' mean electrical power over their hours): {t['aep'] / 1e6:.5g} MWh, "
              f"capacity factor {t['capacity_factor']:.3f}."), "",
             "| component | lifetime damage (ISO 281 / ISO 6336) | from the balls' loads | L10h or S | "
             "requirement (IEC 61400-4) | met |", "| --- | --- | --- | --- | --- | --- |"]
    for j in range(1, 5):
        b = t[f"bearing{j}"]
        lines.append(f"| bearing{j} (C = {b['C'] / 1e3:.1f} kN) | {b['damage']:.4g} | {b['damage_balls']:.4g} | "
                     f"L10h {b['L10h']:.4g} h (balls {b['L10h_balls']:.4g} h) | L10h >= {t['operating_hours']:.0f} h "
                     f"(damage <= {req['damage']:g}) | {yes if b['damage'] <= req['damage'] else no} |")
    for k in (1, 2):
        g = t[f"gear{k}"]
        lines.append(f"| gear{k} root | {g['damage_F']:.4g} | | S_F {g['S_F']:.3g} | S_F >= {req['S_F']} | "
                     f"{yes if g['S_F'] >= req['S_F'] else no} |")
        lines.append(f"| gear{k} flank | {g['damage_H']:.4g} | | S_H {g['S_H']:.3g} | S_H >= {req['S_H']} | "
                     f"{yes if g['S_H'] >= req['S_H'] else no} |")
    lub = lt.lubrication or life.Lubrication()
    lines += ["", f"Modified life (ISO 281 a_ISO: ISO VG {lub.vg:g}, {lub.nu100:g} mm2/s at 100 C, {lub.temperature:g} C, "
              f"cleanliness {lub.cleanliness if lub.e_C is None else 'e_C = %g' % lub.e_C}), static safety (ISO 76, over "
              f"{len(lt.cases)} fatigue and {len(lt.extreme_cases)} extreme cases), gears per engagement peak:", "",
              "| item | value | requirement | met |", "| --- | --- | --- | --- |"]
    for j in range(1, 5):
        b = t[f"bearing{j}"]
        need = f" (needs C = {b['C_required_Lnm'] / 1e3:.4g} kN; L10: {b['C_required_L10'] / 1e3:.4g} kN)" \
            if b["C_required_Lnm"] else (f" (L10 needs C = {b['C_required_L10'] / 1e3:.4g} kN)" if b["C_required_L10"] else "")
        lines.append(f"| L_nm, bearing {j} (a_ISO {b['a_ISO']:.3g}, kappa {b['kappa']:.3g}, e_C {b['e_C']:g}) | "
                     f"L_nmh {b['Lnmh']:.4g} h{need} | >= {t['operating_hours']:.0f} h | "
                     f"{yes if b['damage_nm'] <= req['damage'] else no} |")
        lines.append(f"| S0, bearing {j} (C0 = {b['C0'] / 1e3:.4g} kN, P0max {b['P0_max'] / 1e3:.4g} kN in {b['P0_case']} "
                     f"at {b['P0_time']:.4g} s) | S0 {b['S0']:.3g} | >= {REQUIREMENT_S0:g} | "
                     f"{yes if b['S0'] >= REQUIREMENT_S0 else no} |")
    for k in (1, 2):
        g = t[f"gear{k}"]
        for key, name in (("F", "root"), ("H", "flank")):
            S = g[f"peaks_S_{key}"]
            lines.append(f"| S_{key} per engagement peak, gear {k} {name} | "
                         + (f"S_{key} {S:.3g} | >= {req['S_' + key]} | {yes if S >= req['S_' + key] else no} |" if S is not None
                            else f"not resolved | >= {req['S_' + key]} | - |"))
    unres = t["gear1"]["peaks_unresolved"]
    if unres:
        lines += ["", f"Engagement peaks not counted: {unres}."]
    else:
        lines += ["", f"Engagement peaks counted from {t['gear1']['peaks_source']} "
                      f"({t['gear1']['peaks_cycles']:.4g} load cycles a tooth of gear 1 over the design life)."]
    if lt.indicative:
        lines += ["", "Every verdict is indicative: " + "; ".join(lt.indicative) + "."]
    rev = [(c.name, pc["mesh_reversals"], c.t.size) for c, pc in zip(lt.cases, lt.per_case) if pc["mesh_reversals"]]
    lines.append("")
    if rev:
        lines.append("Mesh force below zero (the back flank, which the model does not have; counted as no tooth load): "
                     + ", ".join(f"{n} in {k} of {m} samples" for n, k, m in rev) + ".")
    else:
        lines.append("Mesh force never below zero in these cases.")
    return "\n".join(lines)


# ---- steady operating points of the project's 1.5 MW turbine (cases until ``hgrbs dlc`` lands) -----------
def operating_point(v: float) -> tuple[float, float]:
    """(n_in [rpm], T_in [N.m]) of the stage in steady wind v [m/s] for the project's rotor
    (turbine/parameters.csv: R 35 m, optimal tip-speed ratio tracking below rated, rated rotor speed 25 rpm,
    upstream ratio 20, efficiency 0.97, 1.5 MW rated): P = eta 1/2 rho pi R^2 v^3 Cp_max, capped at rated."""
    from hgrbs.turbine.parameters import ROTOR_PARAMS, check_params
    from hgrbs.turbine.rotor import optimal_tsr
    if not (V_CUT_IN <= v <= V_CUT_OUT):
        raise LifeInputError("wind speed", v, f"{V_CUT_IN}..{V_CUT_OUT} m/s")
    r = check_params(ROTOR_PARAMS, None, "Rotor")
    lam, cpm = optimal_tsr()
    w_r = min(lam * v / r["R"], r["n_rated"] * math.pi / 30)
    P = min(r["eta_up"] * 0.5 * r["rho_air"] * math.pi * r["R"] ** 2 * v ** 3 * cpm, 1.5e6)
    w_in = w_r * r["ratio_up"]
    return w_in * 30 / math.pi, P / w_in


def record_steady_cases(wind_speeds, out_dir, duration: float = 1.0, dt_out: float = 1e-4) -> list[Path]:
    """Run the library model at the steady operating point of each wind speed (``operating_point``; the
    torque fluctuation torque.T_r = 10 % of the mean torque) and write each run as a recorded-run netCDF
    (``hgrbs simulate``'s format, with the 'wind_speed' attribute).  No turbulence: these cases carry the
    stage's own dynamics at the mean operating points only (the DLC set brings the wind's)."""
    import xarray as xr
    from hgrbs import GearStage, Parameters
    from hgrbs.dofs import INPUT_NAMES
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for v in wind_speeds:
        n, T = operating_point(float(v))
        # the internal torque fluctuation is 10 % of the mean torque (parameters.csv: torque.T_r, assumed
        # 10 % of T_inm), so it follows the operating point
        p = Parameters({"n_in": n, "T_in": T, "torque.T_r": 0.1 * T})
        res = GearStage(p).simulate(duration, dt_out)
        ds = xr.Dataset({nm: ("time", res[nm], {"units": res.unit(nm)}) for nm in res.names},
                        coords={"time": ("time", res.t, {"units": "s"})})
        ds.attrs.update({f"param.{k}": float(x) for k, x in p.items()})
        ds.attrs.update({f"input.{nm}": float(x) for nm, x in zip(INPUT_NAMES, res.u)})
        ds.attrs["wind_speed"] = float(v)
        path = out_dir / f"steady_v{float(v):04.1f}.nc"
        ds.to_netcdf(path, engine="h5netcdf")
        paths.append(path)
    return paths


# ---- the answer's tables as CSV files (``hgrbs life --out DIR``; docs/life.md "The tables") ---------------
LDD_CHANNEL = "shaft1.T"        # the input torque of the stage: the LDD's and the Markov matrix's channel
MARKOV_BINS = 64                # range and mean bins of the Markov matrix by default (their widths: max / 64)
REQUIREMENT_S0 = 2.0
"""Static safety S0 = C0 / P0max asked of the bearings under the extreme loads (IEC 61400-4:2012 as we read it,
S0 >= 2 for ball bearings; check against the licensed text)."""


def markov_matrix(cases, hours, channel: str = LDD_CHANNEL, range_bins: int = MARKOV_BINS,
                  mean_bins: int = MARKOV_BINS, range_width: float | None = None, mean_width: float | None = None):
    """The rainflow (Markov) matrix of ``channel`` over the design life: every cycle and half cycle of each
    case (``rainflow.extract_cycles``, ASTM E1049-85) weighted by the case's seconds of life per second of
    record (hours x 3600 / duration), binned by range and mean.  Range bins are centred on multiples of
    their width (0, w, 2w, ...; w = the largest range / range_bins unless given), mean bins on the smallest
    mean plus multiples of theirs, so a history on a grid of that width lands on the bin centres exactly.
    Returns (range_edges, mean_edges, cycles[range, mean], N_eq = the operating seconds x 1 Hz)."""
    cy = []
    for c, h in zip(cases, hours):
        x = rainflow_matrix_cycles(c.signals[channel])
        x[:, 2] *= h * 3600.0 / (c.t[-1] - c.t[0])
        cy.append(x)
    cy = np.concatenate(cy) if cy else np.zeros((0, 3))
    rmax = float(cy[:, 0].max()) if cy.size else 0.0
    wr = range_width or (rmax / range_bins if rmax > 0 else 1.0)
    r_edges = (np.arange(int(math.floor(rmax / wr + 0.5)) + 2) - 0.5) * wr
    mlo, mhi = (float(cy[:, 1].min()), float(cy[:, 1].max())) if cy.size else (0.0, 0.0)
    wm = mean_width or ((mhi - mlo) / mean_bins if mhi > mlo else 1.0)
    m_edges = mlo + (np.arange(int(math.floor((mhi - mlo) / wm + 0.5)) + 2) - 0.5) * wm
    H = np.histogram2d(cy[:, 0], cy[:, 1], bins=(r_edges, m_edges), weights=cy[:, 2])[0]
    return r_edges, m_edges, H, float(np.sum(hours)) * 3600.0 * DEL_F_EQ


def del_from_markov(r_edges, H, m: float, N_eq: float) -> float:
    """DEL = (sum cycles range_mid^m / N_eq)^(1/m) from a Markov matrix (range bins x mean bins)."""
    mid = 0.5 * (r_edges[1:] + r_edges[:-1])
    return float((np.sum(H.sum(axis=1) * np.abs(mid) ** m) / N_eq) ** (1.0 / m))


def lifetime_dels(lt: Lifetime) -> dict:
    """Lifetime-weighted 1 Hz DELs of each DEL channel: DEL_life = (sum_c h_c DEL_c^m / sum_c h_c)^(1/m), the
    range that N_eq = the operating seconds x 1 Hz times does the lifetime's damage (the cases' 1 Hz DELs
    weighted by their hours; pCrunch's ``compute_total_fatigue`` weights the DELs linearly instead, which is
    below this for m > 1)."""
    h = np.asarray(lt.hours, float)
    out = {}
    for ch in lt.per_case[0]["DEL"]:
        if not all(ch in pc["DEL"] for pc in lt.per_case):
            continue
        out[ch] = {m: float((np.sum(h * np.array([pc["DEL"][ch][m] for pc in lt.per_case]) ** m) / h.sum()) ** (1 / m))
                   for m in DEL_EXPONENTS}
    return out


def _derived(case: Case) -> dict:
    """The channels of the extreme table besides the file's: each bearing's radial load F_r and static
    equivalent load P0 (ISO 76)."""
    from hgrbs import Parameters
    p = case.params if case.params is not None else Parameters()
    s, out = case.signals, {}
    for j in range(1, 5):
        b = f"bearing{j}."
        if all(b + c in s for c in ("F_x", "F_y", "F_z")):
            Fr = np.hypot(s[b + "F_x"], s[b + "F_y"])
            out[b + "F_r"] = Fr
            out[b + "P0"] = life.static_equivalent_load(Fr, s[b + "F_z"], life.BearingGeometry.of(p, j - 1).alpha_0)
    return out


def extreme_table(cases) -> list[dict]:
    """Each channel's largest and smallest value over the cases (fatigue and extreme) with the case and the
    time of the record it occurs at (pCrunch's ``extremes``, one row a channel): the file's channels over
    time and each bearing's F_r and P0."""
    best = {}
    for c in cases:
        units = c.extra.get("units", {})
        chans = {**{k: np.asarray(v, float) for k, v in c.signals.items()}, **_derived(c)}
        for name, x in chans.items():
            if x.shape != c.t.shape or not np.any(np.isfinite(x)):
                continue
            i, k = int(np.nanargmax(x)), int(np.nanargmin(x))
            r = best.setdefault(name, {"channel": name, "unit": units.get(name, "N" if name.endswith(("F_r", "P0")) else ""),
                                       "max": -math.inf, "min": math.inf})
            if x[i] > r["max"]:
                r.update(max=float(x[i]), max_case=c.name, max_time=float(c.t[i]))
            if x[k] < r["min"]:
                r.update(min=float(x[k]), min_case=c.name, min_time=float(c.t[k]))
    return [best[k] for k in sorted(best)]


def write_csv(path: Path, columns, rows) -> Path:
    """A CSV file whose header line names each column with its unit in brackets ('T_low [N m]'); numbers with
    10 significant digits, an empty field for a value that does not apply."""
    import csv
    def cell(v):
        if v is None:
            return ""
        if isinstance(v, (float, np.floating)):
            return f"{float(v):.10g}"
        return str(v)
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(columns)
        for r in rows:
            w.writerow([cell(v) for v in r])
    return path


def write_tables(lt: Lifetime, out, ldd_bins: int = 40, markov_bins: int = MARKOV_BINS) -> list[Path]:
    """The answer's tables as CSV files in ``out`` (docs/life.md "The tables" names each file and column):
    bearings.csv, gears.csv, ldd_input_torque.csv, markov_input_torque.csv, dels_lifetime.csv, extremes.csv,
    sensitivity.csv."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t, req, op = lt.table, REQUIREMENTS, lt.table["operating_hours"]
    lub = lt.lubrication or life.Lubrication()
    paths = []
    # 1. bearings
    rows = []
    for j in range(1, 5):
        b = t[f"bearing{j}"]
        rows.append([f"bearing{j}", b["C"], b["C0"], b["C_u"], b["e_C"], b["nu"], b["kappa"], b["a_ISO"],
                     b["damage"], b["L10h"], b["damage_nm"], b["Lnmh"], op, b["damage"] <= req["damage"],
                     b["damage_nm"] <= req["damage"], b["C_required_L10"], b["C_required_Lnm"], b["P0_max"],
                     b["P0_case"], b["P0_time"], b["S0"], b["S0"] >= REQUIREMENT_S0, b["damage_balls"], b["L10h_balls"]])
    paths.append(write_csv(out / "bearings.csv", [
        "bearing", "C [N]", "C0 [N]", "C_u [N]", "e_C [-]", "nu [mm2/s]", "kappa [-]", "a_ISO [-]",
        "damage_L10 [-]", "L10h [h]", "damage_Lnm [-]", "Lnmh [h]", "operating_hours [h]", "L10h_met [bool]",
        "Lnmh_met [bool]", "C_required_L10 [N]", "C_required_Lnm [N]", "P0_max [N]", "P0_case", "P0_time [s]",
        "S0 [-]", "S0_met [bool]", "damage_balls [-]", "L10h_balls [h]"], rows))
    # 2. gears: time-averaged stress (each sample's interval) and per engagement peak
    rows = []
    for k in (1, 2):
        g = t[f"gear{k}"]
        for mode, key, s_req in (("root", "F", req["S_F"]), ("flank", "H", req["S_H"])):
            rows.append([f"gear{k}", mode, "time-averaged", g[f"damage_{key}"], g[f"S_{key}"], s_req,
                         g[f"S_{key}"] >= s_req, None, "the recorded histories", None])
            S = g[f"peaks_S_{key}"]
            rows.append([f"gear{k}", mode, "engagement peaks", g[f"peaks_damage_{key}"], S, s_req,
                         None if S is None else S >= s_req, g["peaks_cycles"], g["peaks_source"],
                         g["peaks_unresolved"]])
    paths.append(write_csv(out / "gears.csv", ["gear", "mode", "method", "damage [-]", "S [-]", "S_required [-]",
                                               "S_met [bool]", "cycles_per_tooth [-]", "source", "note"], rows))
    # 3. load-duration distribution of the input torque
    edges, hours, revs = load_duration(lt.cases, lt.hours, LDD_CHANNEL, ldd_bins)
    ratio = (lt.cases[0].params.ratio if lt.cases[0].params is not None else 1.0)
    rows = [[edges[i], edges[i + 1], 0.5 * (edges[i] + edges[i + 1]), hours[i], revs[i], revs[i] * ratio,
             revs[i] / (hours[i] * 60.0) if hours[i] > 0 else None] for i in range(ldd_bins)]
    paths.append(write_csv(out / "ldd_input_torque.csv", [
        "T_low [N m]", "T_high [N m]", "T_mid [N m]", "hours [h]", "revolutions_input [rev]",
        "revolutions_output [rev]", "mean_speed_input [rpm]"], rows))
    # 4. Markov matrix of the input torque
    r_edges, m_edges, H, N_eq = markov_matrix(lt.cases, lt.hours, LDD_CHANNEL, markov_bins, markov_bins)
    rows = [[max(r_edges[i], 0.0), r_edges[i + 1], 0.5 * (r_edges[i] + r_edges[i + 1]), m_edges[k], m_edges[k + 1],
             0.5 * (m_edges[k] + m_edges[k + 1]), H[i, k]] for i, k in zip(*np.nonzero(H))]
    paths.append(write_csv(out / "markov_input_torque.csv", [
        "range_low [N m]", "range_high [N m]", "range_mid [N m]", "mean_low [N m]", "mean_high [N m]",
        "mean_mid [N m]", "cycles [-]"], rows))
    # 5. lifetime-weighted DELs
    units = lt.cases[0].extra.get("units", {})
    rows = []
    for ch, d in lifetime_dels(lt).items():
        u = units.get(ch, "N m" if ch.endswith(".T") else "N")
        for m in DEL_EXPONENTS:
            rows.append([ch, u, m, N_eq, d[m], d[m] * (N_eq / 1e7) ** (1 / m)])
    paths.append(write_csv(out / "dels_lifetime.csv", ["channel", "unit", "m [-]", "N_eq [cycles]",
                                                       "DEL_1Hz [unit]", "DEL_1e7 [unit]"], rows))
    # 6. extreme loads over the fatigue and the extreme cases
    rows = [[r["channel"], r["unit"], r["max"], r["max_case"], r["max_time"], r["min"], r["min_case"], r["min_time"]]
            for r in extreme_table(list(lt.cases) + list(lt.extreme_cases))]
    paths.append(write_csv(out / "extremes.csv", ["channel", "unit", "max [unit]", "max_case", "max_time [s]",
                                                  "min [unit]", "min_case", "min_time [s]"], rows))
    # 7. the answer's sensitivity to the site and the availability
    sens = sensitivity(lt)
    cols = list(sens[0])
    unit = {"variant": "", "C": " [m/s]", "operating_hours": " [h]"}
    heads = [c + unit.get(c, " [h]" if c.endswith("L10h") else " [-]") for c in cols]
    paths.append(write_csv(out / "sensitivity.csv", heads, [[r[c] for c in cols] for r in sens]))
    (out / "tables_settings.txt").write_text(
        f"oil ISO VG {lub.vg:g} (nu40 {lub.vg:g} mm2/s, nu100 {lub.nu100:g} mm2/s), operating temperature "
        f"{lub.temperature:g} C, cleanliness {lub.cleanliness if lub.e_C is None else 'e_C = %g' % lub.e_C}; "
        f"{len(lt.cases)} fatigue cases, {len(lt.extreme_cases)} extreme cases; {op:.6g} operating hours\n")
    paths.append(out / "tables_settings.txt")
    return paths
