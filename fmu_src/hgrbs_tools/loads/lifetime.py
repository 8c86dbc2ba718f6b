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


def _read_nc(path: Path, ws) -> list[Case]:
    import xarray as xr
    with xr.open_dataset(path, engine="h5netcdf") as ds:
        ds = ds.load()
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
            out.append(Case(name, t, sig, n_in, float(sub["wind_speed"]), params, w))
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
    return [Case(path.stem, t, sig, n_in, ws, params)]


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


def case_damage(case: Case) -> dict:
    """Damage of every component in one case (hgrbs.life.history_damage) and the case's DELs."""
    from hgrbs import Parameters
    p = case.params if case.params is not None else Parameters()
    d = life.history_damage(p, case.t, case.signals, case.n_in)
    dur = d["duration"]
    d["DEL"] = {n: {m: damage_equivalent_load(x, m, dur) for m in DEL_EXPONENTS}
                for n, x in del_channels(case).items()}
    return d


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

    def rows(self):
        return self.table


def lifetime(cases: list[Case], k: float, C: float, availability: float = AVAILABILITY,
             years: float = DESIGN_YEARS, v_in: float = V_CUT_IN, v_out: float = V_CUT_OUT) -> Lifetime:
    """Weight the cases by the wind distribution over the design life: each wind-speed bin's hours,
    years * 8766 h * availability * P(bin), shared among its cases by their weights; a case's damage per
    hour times its hours, summed, is the lifetime damage.  Per component: lifetime damage D (1 = the rating
    life or the S-N curve consumed), L10h = operating hours / D (bearings), S_H, S_F = D^(-1/p) over the
    design life (gears)."""
    if not cases:
        raise LifeInputError("cases", 0, "at least one load case")
    if not (0 < availability <= 1):
        raise LifeInputError("availability", availability, "(0, 1]")
    if not years > 0:
        raise LifeInputError("design life", years, "> 0 years")
    speeds, edges, prob = bin_probabilities([c.wind_speed for c in cases], k, C, v_in, v_out)
    per_case = [case_damage(c) for c in cases]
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
            table[comp] = dict(damage=D, damage_balls=Db, L10h=op_hours / D if D > 0 else math.inf,
                               L10h_balls=op_hours / Db if Db > 0 else math.inf, C=per_case[0][comp]["C"],
                               per_case=[h / (pc["duration"] / 3600.0) * pc[comp]["damage"]
                                         for h, pc in zip(hours, per_case)])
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
    table["operating_hours"] = op_hours
    return Lifetime(cases, per_case, hours, speeds, edges, prob, k, C, availability, years, table,
                    trust(cases, v_in, v_out))


def load_duration(cases: list[Case], hours, channel: str = "shaft1.T", bins: int = 40):
    """Load duration distribution of the input torque (ISO 6336-6 / IEC 61400-4 style): over the design life,
    the hours and the input-shaft revolutions spent in each torque bin.  Returns (edges [N.m], hours, revs)."""
    allv = np.concatenate([np.asarray(c.signals[channel], float) for c in cases])
    edges = np.linspace(min(0.0, allv.min()), allv.max() * 1.0001, bins + 1)
    h_bin = np.zeros(bins)
    r_bin = np.zeros(bins)
    for c, h in zip(cases, hours):
        dt = life.interval_weights(c.t)
        x = np.asarray(c.signals[channel], float)
        n = np.broadcast_to(np.asarray(c.n_in, float), c.t.shape)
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
             f"C = {lt.C:.3f} m/s: {t['operating_hours']:.0f} operating hours from {len(lt.cases)} cases.", "",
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
