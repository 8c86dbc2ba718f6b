"""The paper's claims against the numbers: the verdict rules as a table, and the report they fill.

Each row of ``RULES`` is one claim of the paper: its sentence (``claim``), the signals the sentence covers
(``signals``: every one of them is read), the rule that turns the numbers into a verdict (``rule``), its
threshold, and, where the verdict follows from the model's structure whatever the numbers, the reason
(``by_construction``).  ``claims(numbers, params)`` evaluates the table on ``numbers.json``;
``render_report`` fills the report template with it.

Every reading of a line goes through ``Readings``: a line amplitude, a ratio of two, or a trend over a sweep
is refused (``AbsentLineError``) when a line it reads is below ``hgrbs.analysis.PRESENCE_RULE`` (the one
presence rule, also ``hgrbs run``'s and the figures').  A rule that meets an absent line must say so
("absent at 50 µm (-68 dB)"); it cannot quote the number or a trend of it.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from hgrbs.analysis import PRESENCE_RULE
from hgrbs_tools.common.plotting import fine_display

LATERAL_DRIVING = ("gear1.x", "gear1.y", "gear1.z", "bearing1.x", "bearing1.y", "bearing1.z")
LATERAL_DRIVEN = ("gear2.x", "gear2.y", "gear2.z", "bearing3.x", "bearing3.y", "bearing3.z")
TORSION = ("shaft1.twist", "shaft2.twist", "mesh.DTE")
LATERAL_ALL = LATERAL_DRIVING + LATERAL_DRIVEN
TORSION_ALL = TORSION + ("gear1.theta", "gear2.theta")
GEARS = ("gear1.x", "gear1.y", "gear1.z", "gear2.x", "gear2.y", "gear2.z")


# the report's rules, stated once (the template quotes them; every row that uses one says so)
APPEARS_RULE = ("a line *appears* (is *obvious*) in the signals a sentence names when it is present by the "
                "presence rule in every one of them; 'partly' when in some, 'differs' when in none")
TREND_RULE = ("a trend over a sweep is read from the present points only, and only when the line is present at "
              "both ends and at three quarters of the points; a dip whose lowest point falls below the presence "
              "rule has its minimum there (the level, not the amplitude, is read)")


class AbsentLineError(ValueError):
    """A verdict or a trend read a line that is below the presence rule: an error of the report generator."""


# ---- formatting ----------------------------------------------------------------------------------------

def fmt(v, unit=None, sig=3):
    """A value in SI shown in its display unit (µm, µrad, kN) with ``sig`` significant digits."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    scale, du = fine_display(unit) if unit else (1.0, "")
    x = float(v * scale)
    s = f"{x:.{sig}g}" if x != 0 and abs(x) < 1e-3 else np.format_float_positional(x, precision=sig,
                                                                                   fractional=False, trim="-")
    return s + (f" {du}" if du else "")


# ---- guarded readings ----------------------------------------------------------------------------------

@dataclass
class Curve:
    """One line's amplitude along a swept parameter with its presence at every point."""
    name: str
    x: np.ndarray
    y: np.ndarray
    present: np.ndarray
    unit: str = ""

    @property
    def all_present(self) -> bool:
        return bool(np.all(self.present))

    def values(self) -> np.ndarray:
        """The amplitudes; refused when a point is absent."""
        if not self.all_present:
            bad = [f"{v:g}" for v, p in zip(self.x, self.present) if not p]
            raise AbsentLineError(f"{self.name}: absent (below the presence rule) at {', '.join(bad)}; a "
                                  f"trend or range of it is not a reading")
        return self.y

    def present_part(self):
        """(x, y) of the present points only."""
        return self.x[self.present], self.y[self.present]

    def absent_text(self, xunit="") -> str:
        bad = [f"{v:g}" for v, p in zip(self.x, self.present) if not p]
        return (f"{self.name} absent at {len(bad)} of {self.x.size} points"
                + (f" ({', '.join(bad[:4])}{'…' if len(bad) > 4 else ''}{' ' + xunit if xunit else ''})"))


def trend(x, y, unit: str = "", tol: float = 0.1) -> str:
    """'rises', 'falls', 'dips to a minimum at X', 'peaks at X' or 'flat' (within ``tol`` relative) for a
    curve y(x); a ``Curve`` with an absent point is refused (``AbsentLineError``)."""
    if isinstance(y, Curve):
        y = y.values()
    x, y = np.asarray(x, float), np.asarray(y, float)
    if np.nanmax(y) <= (1 + tol) * np.nanmin(y):
        return "flat"
    i0, i1 = int(np.nanargmin(y)), int(np.nanargmax(y))
    if 0 < i1 < y.size - 1 and y[i1] > (1 + tol) * max(y[0], y[-1]):
        return f"peaks at {x[i1]:g}{' ' + unit if unit else ''}"
    if 0 < i0 < y.size - 1 and y[i0] < min(y[0], y[-1]) / (1 + tol):
        return f"dips to a minimum at {x[i0]:g}{' ' + unit if unit else ''}"
    return "rises" if y[-1] > y[0] else "falls"


class Readings:
    """Guarded access to numbers.json: single runs (``R``) and sweep curves."""

    def __init__(self, N: dict):
        self.N = N
        self.R = N["runs"]

    # single runs
    def sig(self, run, s) -> dict:
        return self.R[run][s]

    def line(self, run, s, lab) -> dict:
        return self.R[run][s]["lines"].get(lab, {"a": float("nan"), "dB": float("nan"), "present": False})

    def present(self, run, s, lab) -> bool:
        return bool(self.line(run, s, lab)["present"])

    def level(self, run, s, lab) -> float:
        """dB re the signal's largest line: allowed for a line that is absent (it says how far below)."""
        v = self.line(run, s, lab)["dB"]
        return float("nan") if v is None else float(v)

    def amp(self, run, s, lab) -> float:
        ln = self.line(run, s, lab)
        if not ln["present"]:
            raise AbsentLineError(f"run {run}, {s} {lab}: absent ({self.level(run, s, lab):+.0f} dB re the "
                                  f"largest line); its amplitude is not a reading")
        return float(ln["a"])

    def ratio(self, run_b, run_a, s, lab) -> float:
        return self.amp(run_b, s, lab) / self.amp(run_a, s, lab)

    def ratio_text(self, run_b, run_a, s, lab, names=("a", "b")) -> str:
        """'×1.99' when the line is present in both runs, else which run lacks it."""
        miss = [f"{nm} ({self.level(r, s, lab):+.0f} dB)" if math.isfinite(self.level(r, s, lab))
                else f"{nm} (no line present in the signal)"
                for r, nm in ((run_a, names[0]), (run_b, names[1])) if not self.present(r, s, lab)]
        if miss:
            return f"absent at {', '.join(miss)}"
        return f"×{self.ratio(run_b, run_a, s, lab):.2f}"

    def text(self, run, s, lab) -> str:
        if self.present(run, s, lab):
            return f"{lab} {fmt(self.amp(run, s, lab), self.R[run][s]['unit'])} ({self.level(run, s, lab):+.0f} dB)"
        lv = self.level(run, s, lab)
        return f"{lab} absent ({lv:+.0f} dB)" if math.isfinite(lv) else f"{lab} absent"

    def p2p(self, run, s) -> float:
        return float(self.R[run][s]["p2p"])

    def p2p_text(self, run, s) -> str:
        return fmt(self.p2p(run, s), self.R[run][s]["unit"])

    def main(self, run, s) -> str:
        r = self.R[run][s]["rank"]
        return r[0][0] if r else "none"

    def rank_text(self, run, s, k=4) -> str:
        sig = self.R[run][s]
        r = sig["rank"][:k]
        return " > ".join(f"{lab} {fmt(a, sig['unit'])}" for lab, a in r) if r else "no line present"

    def present_set(self, run, s, named_only=True) -> set:
        return {lab for lab, _ in self.R[run][s]["rank"]
                if not (named_only and lab.startswith(("peak", "fn=")))}

    # sweeps
    def x(self, sweep) -> np.ndarray:
        S = self.N[sweep]
        key = {"speed": "n_in", "speed_cm1": "n_in", "eccentricity": "rho", "clearance": "gamma_0"}[sweep]
        x = np.array(S.get(key, self.N["speed"]["n_in"] if sweep == "speed_cm1" else None), float)
        return x * (1e6 if key in ("rho", "gamma_0") else 1.0)

    def curve(self, sweep, key) -> Curve:
        c = self.N[sweep]["curves"][key]
        y = np.array([np.nan if v is None else v for v in c["a"]], float)
        pres = np.array([ch == "1" for ch in c["present"]], bool)
        return Curve(key, self.x(sweep), y, pres, c.get("unit", ""))


# ---- the table -----------------------------------------------------------------------------------------

@dataclass
class Rule:
    row: int
    claim: str                       # the paper's sentence (section)
    signals: tuple                   # every signal the sentence covers; the rule reads each
    rule: str                        # how the numbers decide
    threshold: str                   # the number that decides
    by_construction: str = ""        # why the verdict holds whatever the numbers (if it does)
    fn: object = field(default=None, repr=False)


RULES: list[Rule] = []


def rule(row, claim, signals, how, threshold, by_construction=""):
    def deco(fn):
        RULES.append(Rule(row, claim, tuple(signals), how, threshold, by_construction, fn))
        return fn
    return deco


def _short(s):
    return s.replace("bearing", "b").replace("gear", "g").replace(".twist", "tw")


# 1-11: the reference case (Figs. 5-7, 500 r/min)

def _y_largest(G, body):
    """The verdict of "y amplitude larger than x and z" for ``body`` (gear1, gear2) at 500 r/min."""
    g = {d: G.p2p("500", f"{body}.{d}") for d in "xyz"}
    return (f"{body} p-p x {G.p2p_text('500', body + '.x')}, y {G.p2p_text('500', body + '.y')}, z "
            f"{G.p2p_text('500', body + '.z')}", "confirmed" if g["y"] > max(g["x"], g["z"]) else "differs")


@rule(1, "Sec. 3, Fig. 5: driving gear, y amplitude larger than x and z", ("gear1.x", "gear1.y", "gear1.z"),
      "p-p of y against p-p of x and z", "p-p(y) > max(p-p(x), p-p(z))")
def _r1(G, P):
    return _y_largest(G, "gear1")


@rule(2, "Fig. 5: f1 is the main frequency in x and z, f2 in y (driving gear and bearing)", LATERAL_DRIVING,
      "the largest present line of each signal; a T_r = 0 run decides whether the assumed T_r is the cause",
      "main line = f1 (x, z), f2 (y) in all six")
def _r2(G, P):
    want = {s: ("f2" if s.endswith(".y") else "f1") for s in LATERAL_DRIVING}
    ok = [s for s in want if G.main("500", s) == want[s]]
    ok0 = [s for s in want if G.main("500_Tr0", s) == want[s]]
    our = "; ".join(f"{s}: {G.rank_text('500', s, 3)}" for s in want) + "; **with T_r = 0** the main lines: " + \
        ", ".join(f"{_short(s)} {G.main('500_Tr0', s)}" for s in want)
    if len(ok) == len(want):
        return our, "confirmed"
    v = f"differs in {len(want) - len(ok)} of 6 (holds in {', '.join(ok) or 'none'}); with T_r = 0 "
    v += ("it holds in all six: the assumed T_r is the cause" if len(ok0) == len(want) else
          f"it holds in {len(ok0)} of 6: the assumed T_r is not the whole cause; the torque line f_t and the "
          "ball-pass lines f3/f4 lead")
    return our, v


@rule(3, "Fig. 5: f1 and f2 appear in all directions (driving gear and bearing)", LATERAL_DRIVING,
      "presence of f1 and f2 in each signal (the \"appears\" rule)", "present in all six")
def _r3(G, P):
    word, miss = appears(G, "500", LATERAL_DRIVING, ("f1", "f2"))
    our = "; ".join(f"{lab}: " + ", ".join(f"{_short(s)} {G.level('500', s, lab):+.0f}" for s in LATERAL_DRIVING)
                    for lab in ("f1", "f2")) + " dB (re each signal's largest line)"
    return our, word + ("" if word == "confirmed" else ": absent (below the presence rule) " + _missing_text(G, "500", miss))


@rule(4, "Fig. 5: f_t and f3 appear in z of the driving shaft and bearing", ("gear1.z", "bearing1.z"),
      "presence of f_t and f3 (the \"appears\" rule)", "present in both")
def _r4(G, P):
    word, miss = appears(G, "500", ("gear1.z", "bearing1.z"), ("f_t", "f3"))
    return ("; ".join(f"{s}: {G.text('500', s, 'f3')}, {G.text('500', s, 'f_t')}" for s in ("gear1.z", "bearing1.z")),
            word + ("" if word == "confirmed" else ": absent " + _missing_text(G, "500", miss)))


_XY = ("gear1.x", "gear1.y", "gear2.x", "gear2.y", "bearing1.x", "bearing1.y", "bearing3.x", "bearing3.y")


@rule(5, "Figs. 5-6: f2 − f1 (25 Hz), f2 + f1 (41.7 Hz) and 2f2 appear in x and y", _XY,
      "presence of each of the three lines in each x and y signal (the \"appears\" rule); where absent, the level "
      "re the largest line and over the local floor says whether the line is in the spectrum at all",
      "each present in all eight")
def _r5(G, P):
    labs = ("f2-f1", "f2+f1", "2f2")
    word, miss = appears(G, "500", _XY, labs)
    pres = {lab: [s for s in _XY if G.present("500", s, lab)] for lab in labs}
    best = {lab: max(_XY, key=lambda s: G.level("500", s, lab)) for lab in labs}
    fl = {lab: G.line("500", best[lab], lab).get("floor_dB") for lab in labs}
    our = "; ".join(f"{lab}: present in {', '.join(pres[lab]) or 'none'} (strongest {G.level('500', best[lab], lab):+.0f} dB "
                    f"in {best[lab]}, {'n/a' if fl[lab] is None else format(fl[lab], '+.0f')} dB over its local floor)"
                    for lab in labs)
    # a line 14 dB (5x) over its local floor is in the spectrum: the model makes it, the 40 dB cut hides it
    made = [lab for lab in labs if not pres[lab] and fl[lab] is not None and fl[lab] >= 14]
    flat = [lab for lab in labs if not pres[lab] and lab not in made]
    v = word
    if made:
        v += (": " + ", ".join(f"{lab} is in the spectrum ({G.level('500', best[lab], lab):+.0f} dB, "
                                f"{fl[lab]:+.0f} dB over its floor) without contact loss, below the {-G.N['within_db']:g} dB cut"
                                for lab in made))
    if flat:
        v += ("; " if made else ": ") + ", ".join(flat) + " not over the local floor (not in the spectrum)"
    return our, v


@rule(6, "Fig. 5: f_m appears in all three directions but weakly", LATERAL_DRIVING,
      "presence and level of f_m in each signal", "present and below −10 dB re the largest line in all six")
def _r6(G, P):
    bad = [s for s in LATERAL_DRIVING if not (G.present("500", s, "f_m") and G.level("500", s, "f_m") < -10)]
    return (", ".join(f"{_short(s)}: {G.text('500', s, 'f_m')}" for s in LATERAL_DRIVING),
            "confirmed" if not bad else "differs in " + ", ".join(bad) + " (absent or not weak)")


@rule(7, "Fig. 6: driven-gear y amplitude larger than x and z", ("gear2.x", "gear2.y", "gear2.z"),
      "p-p of y against x and z", "p-p(y) > max(p-p(x), p-p(z))")
def _r7(G, P):
    return _y_largest(G, "gear2")


@rule(8, "Fig. 6: f4 and f_t in the driven bearing (x)", ("bearing3.x",), "presence of f4 and f_t (the \"appears\" rule)",
      "both present")
def _r8(G, P):
    word, miss = appears(G, "500", ("bearing3.x",), ("f4", "f_t"))
    return (f"bearing3.x: {G.text('500', 'bearing3.x', 'f4')}, {G.text('500', 'bearing3.x', 'f_t')}",
            word + ("" if word == "confirmed" else ": absent " + _missing_text(G, "500", miss)))


@rule(9, "Fig. 7: driving-gear torsion positive, driven negative", ("gear1.theta", "gear2.theta", "shaft1.twist",
                                                                    "shaft2.twist"),
      "sign of the mean gear angles θ1, θ2 (the paper's Fig. 7 quantities); the twists beside them",
      "θ1 > 0 > θ2",
      by_construction="the mean angles are the static windup under the torque, measured from the nominal motion "
      "with the input terminal as reference: their signs follow from that reference and the sense of the torque, "
      "a convention (the paper's from its choice of meshing direction), whatever the dynamics")
def _r9(G, P):
    m1, m2 = G.sig("500", "gear1.theta")["mean"], G.sig("500", "gear2.theta")["mean"]
    our = (f"mean θ1 (gear1.theta) {fmt(m1, 'rad')}, θ2 (gear2.theta) {fmt(m2, 'rad')}; twists shaft1.twist "
           f"{fmt(G.sig('500', 'shaft1.twist')['mean'], 'rad')}, shaft2.twist {fmt(G.sig('500', 'shaft2.twist')['mean'], 'rad')}")
    if m1 > 0 > m2:
        return our, "confirmed"
    return our, ("differs: θ1 and θ2 both " + ("negative" if m1 < 0 and m2 < 0 else "positive" if m1 > 0 and m2 > 0
                                                 else "of the other signs") + " (a sign convention)")


@rule(10, "Fig. 7: \"pinion torsional amplitude is bigger\"; same paragraph: \"the meshing frequency of driving "
          "shaft is considerably higher than that of the driven shaft\"", ("shaft1.twist", "shaft2.twist"),
      "p-p of the two twists; f_m line of the two twists", "p-p(shaft2) > p-p(shaft1); f_m(shaft1) > 2 f_m(shaft2)")
def _r10(G, P):
    t1, t2 = G.p2p("500", "shaft1.twist"), G.p2p("500", "shaft2.twist")
    our = (f"p-p shaft1.twist {G.p2p_text('500', 'shaft1.twist')} (driving, 100 teeth), shaft2.twist "
           f"{G.p2p_text('500', 'shaft2.twist')} (pinion: driven, 25 teeth); f_m line: "
           f"{G.text('500', 'shaft1.twist', 'f_m')} vs {G.text('500', 'shaft2.twist', 'f_m')}")
    v = "pinion amplitude bigger: " + ("confirmed" if t2 > t1 else "differs") + "; f_m of the driving shaft higher: "
    if G.present("500", "shaft1.twist", "f_m") and G.present("500", "shaft2.twist", "f_m"):
        v += "confirmed" if G.amp("500", "shaft1.twist", "f_m") > 2 * G.amp("500", "shaft2.twist", "f_m") else "differs"
    elif G.present("500", "shaft1.twist", "f_m"):
        v += "confirmed (absent in the driven shaft)"
    else:
        v += "differs (absent in the driving shaft)"
    return our, v


@rule(11, "Sec. 3: the bearing variable-stiffness frequency does not appear in the torsional direction", TORSION_ALL,
      "presence of f3 and f4 in every torsional signal, both clearance models", "absent in all")
def _r11(G, P):
    parts, verd = [], []
    for run, cm in (("500", 0), ("500_cm1", 1)):
        found = [f"{s} {G.text(run, s, lab)}" for s in TORSION_ALL for lab in ("f3", "f4") if G.present(run, s, lab)]
        parts.append(f"clearance_model {cm}: {', '.join(found) or 'f3, f4 absent'}")
        verd.append(f"cm {cm}: " + ("differs: it appears" if found else "confirmed"))
    return "; ".join(parts), "; ".join(verd)


# 12-14, 31: 700 r/min (Figs. 8-10)

@rule(12, "Sec. 3.1: at 700 r/min the driven gear's x and y amplitudes clearly increase", ("gear2.x", "gear2.y"),
      "p-p ratio 700/500 r/min", "both > 1.1")
def _r12(G, P):
    rx = G.p2p("700", "gear2.x") / G.p2p("500", "gear2.x")
    ry = G.p2p("700", "gear2.y") / G.p2p("500", "gear2.y")
    return (f"gear2 p-p x {G.p2p_text('500', 'gear2.x')} -> {G.p2p_text('700', 'gear2.x')} (×{rx:.2f}), y "
            f"{G.p2p_text('500', 'gear2.y')} -> {G.p2p_text('700', 'gear2.y')} (×{ry:.2f})",
            "confirmed" if rx > 1.1 and ry > 1.1 else "differs")


@rule(13, "Sec. 3.1: at 700 r/min the torsional amplitudes increase a little", TORSION,
      "p-p ratio 700/500 r/min", "all three in (1.0, 1.5)")
def _r13(G, P):
    r = {s: G.p2p("700", s) / G.p2p("500", s) for s in TORSION}
    return (", ".join(f"p-p {s} ×{v:.2f}" for s, v in r.items()) + " (500 -> 700 r/min)",
            "confirmed" if all(1.0 < v < 1.5 for v in r.values()) else "differs")


@rule(14, "Sec. 3.1: at 700 r/min f1 is the main frequency of the driven gear in x", ("gear2.x",),
      "largest present line; T_r = 0 run decides whether T_r is the cause", "main line = f1")
def _r14(G, P):
    ok, ok0 = G.main("700", "gear2.x") == "f1", G.main("700_Tr0", "gear2.x") == "f1"
    return (f"gear2.x at 700: {G.rank_text('700', 'gear2.x')}; with T_r = 0: {G.rank_text('700_Tr0', 'gear2.x')}",
            "confirmed" if ok else ("differs; with T_r = 0 " + ("it holds: T_r is the cause" if ok0 else
                                    "still differs: not T_r; f1 is weak on the driven shaft (no eccentric load "
                                    "of its own at f1)")))


# 15-19, 32, 33: the speed sweep (Figs. 11-12)

def _at(t: str) -> float:
    """The location X of a trend text 'peaks at X ...' / 'dips to a minimum at X ...'."""
    m = re.search(r"\bat (-?[0-9.]+)", t)
    return float(m.group(1)) if m else float("nan")


def trend_readable(c: Curve) -> bool:
    """``TREND_RULE``'s condition: present at both ends and at >= 3/4 of the points."""
    return bool(c.present[0] and c.present[-1] and c.present.mean() >= 0.75)


def _trend_or_absent(G, sweep, key, unit="r/min"):
    """The trend of a sweep curve by ``TREND_RULE``: read from its present points only, when the line is
    present at both ends and at >= 75 % of the points (the absent ones named and left out), else no trend.
    A dip whose present minimum has an absent neighbour at a lower level (dB re the signal's largest line at
    that point, ``top``) has its minimum at that absent point: the line falls below the rule there."""
    c = G.curve(sweep, key)
    if c.all_present:
        return trend(c.x, c, unit)
    if not trend_readable(c):
        return c.absent_text(unit) + ": no trend read"
    x, y = c.present_part()
    t = trend(x, y, unit)
    if t.startswith("dips"):
        sig = key.split("@")[0]
        top = np.array([np.nan if v is None else v for v in G.N[sweep]["top"].get(sig, [None] * c.x.size)], float)
        lev = 20 * np.log10(np.maximum(c.y, 1e-300) / top)
        k = int(np.argmin(np.where(c.present, c.y, np.inf)))
        near = [j for j in (k - 1, k + 1) if 0 < j < c.x.size - 1 and not c.present[j]
                and np.isfinite(lev[j]) and lev[j] < lev[k]]
        if near:
            j = min(near, key=lambda q: lev[q])
            return (f"dips to a minimum at {c.x[j]:g}{' ' + unit if unit else ''}, where it falls below the presence "
                    f"rule ({lev[j]:+.0f} dB; lowest present point {c.x[k]:g}, {lev[k]:+.0f} dB) "
                    f"({c.absent_text(unit)}: left out)")
    return t + f" ({c.absent_text(unit)}: left out)"


def appears(G, run, signals, labels):
    """``APPEARS_RULE`` for each of ``labels`` over ``signals``: (verdict word, {label: [signals lacking it]})."""
    miss = {lab: [s for s in signals if not G.present(run, s, lab)] for lab in labels}
    n_miss = sum(len(v) for v in miss.values())
    word = ("confirmed" if n_miss == 0 else "differs" if n_miss == len(signals) * len(labels) else "partly")
    return word, miss


def _missing_text(G, run, miss):
    return ", ".join(f"{lab} in {s} ({G.level(run, s, lab):+.0f} dB)" for lab, v in miss.items() for s in v)


@rule(15, "Fig. 11: f_m decreases then increases with speed, minimum near 650 r/min (x, y, z)", GEARS,
      "trend of the f_m line over the speeds (the trend rule); the end-to-end ratio against the ×(n_max/n_min)² a "
      "force growing with ω² would give", "a minimum in 600-700 r/min in >= 4 of 6")
def _r15(G, P):
    tr = {s: _trend_or_absent(G, "speed", f"{s}@f_m") for s in GEARS}
    ok = sum(t.startswith("dips") and 600 <= _at(t) <= 700 for t in tr.values())
    x = G.x("speed")
    w2 = (x[-1] / x[0]) ** 2
    ends = {s: G.curve("speed", f"{s}@f_m") for s in GEARS}
    r = {s: c.y[-1] / c.y[0] for s, c in ends.items() if c.present[0] and c.present[-1]}
    cr = sorted(c["n_in"] for c in G.N["campbell"]["crossings"] if c["excitation"] == "f_m")
    our = ("f_m line: " + "; ".join(f"{s} {t}" for s, t in tr.items())
           + f"; {x[0]:g} -> {x[-1]:g} r/min: " + ", ".join(f"{_short(s)} ×{v:.2f}" for s, v in r.items())
           + f" (a force ∝ ω² would give ×{w2:.0f}); f_m crosses modes at n_in = "
           + ", ".join(f"{v:.0f}" for v in cr))
    if ok >= 4:
        return our, "confirmed"
    v = "differs in trend (not only in location): no minimum in 600-700 r/min"
    if r:
        lo, hi = min(r.values()), max(r.values())
        # the explanation is checked against the row's own numbers: an ω² law only if the rise is near it
        law = ("the rise follows a force ∝ ω²" if 0.7 * w2 <= lo and hi <= 1.3 * w2 else
               f"the rise ×{lo:.2f}-{hi:.2f} is far from the ×{w2:.0f} of a force ∝ ω²: the mesh excitation k_m e_r "
               "(Eq. 5's transmission error) does not depend on speed, only its damping part c_m ė grows (∝ ω); the "
               "response rises towards the modes f_m "
               f"crosses ({cr[0]:.0f}-{cr[-1]:.0f} r/min, Campbell table)" if cr else
               f"the rise ×{lo:.2f}-{hi:.2f} is far from the ×{w2:.0f} of a force ∝ ω²")
        pk = {s: _at(t) for s, t in tr.items() if t.startswith("peaks")}
        near = {s: min(cr, key=lambda q: abs(q - n)) for s, n in pk.items()} if cr else {}
        v += "; " + law + "".join(f"; {_short(s)} peaks at {pk[s]:g} r/min, {abs(pk[s] - q):.0f} r/min from the f_m "
                                  f"crossing at {q:.0f}" for s, q in near.items())
    return our, v


def _speed_trend(G, signal, line):
    """(text, trend) of ``signal``'s ``line`` over the speed sweep: first and last value and the trend, or
    (the refusal, None) when the line is below the presence rule."""
    c = G.curve("speed", f"{signal}@{line}")
    t = _trend_or_absent(G, "speed", f"{signal}@{line}")
    if "no trend" in t:
        return t, None
    return f"{signal} {line} {fmt(c.y[0], 'm')} ({c.x[0]:g}) -> {fmt(c.y[-1], 'm')} ({c.x[-1]:g}): {t}", t


@rule(16, "Fig. 11: f1 in x decreases then increases, minimum at 500 r/min", ("gear1.x",),
      "trend of gear1.x f1 over speed (the trend rule)", "a minimum (dips)")
def _r16(G, P):
    text, t = _speed_trend(G, "gear1.x", "f1")
    if t is None:
        return text, "not read: the line is below the presence rule"
    return (text, "confirmed" if t.startswith("dips") else "differs: the eccentric load m ρ ω² grows with n² and no "
            "mode is near f1")


@rule(17, "Fig. 11: f2 in y peaks at 500 r/min", ("gear1.y",), "trend of gear1.y f2 over speed (the trend rule)",
      "a peak within 60 r/min of 500")
def _r17(G, P):
    text, t = _speed_trend(G, "gear1.y", "f2")
    if t is None:
        return text, "not read: the line is below the presence rule"
    return (text, "confirmed" if t.startswith("peaks") and abs(_at(t) - 500) <= 60 else "differs (as row 16)")


@rule(18, "Fig. 11: the bearing variable-stiffness frequency shows no obvious change with speed",
      ("bearing3.x", "bearing3.y", "bearing3.z", "bearing1.x", "bearing1.y", "bearing1.z"),
      "max/min over the speeds where present of f4 (bearing 3) and f3 (bearing 1), both clearance models",
      "max/min < 3 in every signal")
def _r18(G, P):
    parts, verd = [], []
    for tag, sw in (("cm 0", "speed"), ("cm 1", "speed_cm1")):
        rs, big = [], []
        for s, lab in [(f"bearing3.{d}", "f4") for d in "xyz"] + [(f"bearing1.{d}", "f3") for d in "xyz"]:
            c = G.curve(sw, f"{s}@{lab}")
            x, y = c.present_part()
            if y.size < 2:
                rs.append(f"{_short(s)} {lab} present at {y.size} speeds")
                continue
            k = int(np.argmax(y))
            rs.append(f"{_short(s)} {lab} ×{y.max() / y.min():.0f} (max {fmt(y[k], 'm')} at {x[k]:g})")
            if y.max() / y.min() >= 3:
                big.append(s)
        parts.append(f"{tag}: " + ", ".join(rs))
        verd.append(f"{tag}: " + ("confirmed" if not big else f"differs in {len(big)} of 6: the ball-pass lines "
                                  "resonate where they meet modes (Campbell)"))
    return "; ".join(parts), "; ".join(verd)


@rule(19, "Fig. 12: the driven-torsion f2 line decreases then increases, minimum at 600 r/min",
      ("gear2.theta", "shaft2.twist"), "trend of f2 over speed in the driven gear's angle and the driven twist (the trend rule)",
      "a minimum within 60 r/min of 600")
def _r19(G, P):
    t_th = _trend_or_absent(G, "speed", "gear2.theta@f2")
    t_tw = _trend_or_absent(G, "speed", "shaft2.twist@f2")
    f_ar = math.sqrt(P["shaft2.k_t"] / P["load.J"]) / (2 * math.pi)
    n_ar = 60 * f_ar / P.ratio
    our = (f"gear2.theta f2 (the paper's absolute angle θ2): {t_th}; shaft2.twist f2: {t_tw}; the load's "
           f"antiresonance √(k_t2/J_l)/2π = {f_ar:.1f} Hz puts f2 on it at n_in = {n_ar:.0f} r/min")
    if t_th.startswith("dips") and abs(_at(t_th) - 600) <= 60:
        v = f"confirmed in gear2.theta: minimum at {_at(t_th):g} r/min"
    elif t_th.startswith("dips"):
        nmin = _at(t_th)
        v = (f"differs: gear2.theta has a minimum at {nmin:g} r/min, {abs(nmin - 600):.0f} r/min from 600 (threshold 60)"
             + (f"; it is the load's antiresonance ({abs(nmin - n_ar):.0f} r/min from it), which a reconstructed k_t2 "
                f"and J_l put there" if abs(nmin - n_ar) <= 20 else ""))
    else:
        v = "differs: no minimum in gear2.theta"
    return our, v + ("" if t_tw.startswith("dips") else "; the twist shows no dip")


@rule(32, "Fig. 11: driven x f2 peaks at n2 = 2000 r/min, driven z f1 peaks at n2 = 2600, driving z f2 peaks at "
          "n1 = 650", ("gear2.x", "gear2.z", "gear1.z"), "speed of the largest present value, where the trend rule reads the line",
      "within 200 r/min of n2 = 2000 and 50 r/min of n1 = 650")
def _r32(G, P):
    ratio = P.ratio
    out, pk = [], {}
    for key, paper in (("gear2.x@f2", "n2 = 2000"), ("gear2.z@f1", "n2 = 2600"), ("gear1.z@f2", "n1 = 650")):
        c = G.curve("speed", key)
        t = _trend_or_absent(G, "speed", key)
        if "no trend" in t:
            out.append(t + ", no peak read")
            continue
        x, y = c.present_part()
        k = int(np.argmax(y))
        pk[key] = x[k]
        out.append(f"{key} largest at n_in = {x[k]:g} (n2 = {ratio * x[k]:g}; paper {paper}), {t}")
    ok = ("gear2.x@f2" in pk and abs(ratio * pk["gear2.x@f2"] - 2000) <= 200 and "gear1.z@f2" in pk
          and abs(pk["gear1.z@f2"] - 650) <= 50)
    return "; ".join(out), ("confirmed" if ok else "differs: the rotational lines grow with speed (unbalance ~ n²) "
                            "unless a mode intervenes")


_R33 = ("gear1.theta", "gear2.theta", "shaft1.twist", "shaft2.twist", "mesh.DTE")


@rule(33, "Fig. 12: the torsional f1 line peaks at n2 = 2400 r/min", _R33,
      "trend of f1 over speed (the trend rule) in the gear angles θ1, θ2 (the paper's quantities), the twists and "
      "the transmission error", "a peak within 60 r/min of n_in = 2400 / i in any of them")
def _r33(G, P):
    t = {s: _trend_or_absent(G, "speed", f"{s}@f1") for s in _R33 if f"{s}@f1" in G.N["speed"]["curves"]}
    our = "; ".join(f"{s} f1 {v}" for s, v in t.items()) + f" (paper: peak at n2 = 2400, n_in = {2400 / P.ratio:g})"
    read = {s: v for s, v in t.items() if "no trend" not in v}
    for s in read:
        c = G.curve("speed", f"{s}@f1")
        x, y = c.present_part()
        read[s] = read[s].split(" (")[0] + f" {fmt(y[0], c.unit)} -> {fmt(y[-1], c.unit)}"
    our += "; read: " + (", ".join(f"{s} f1 {v}" for s, v in read.items()) or "none")
    if any(v.startswith("peaks") and abs(_at(v) - 2400 / P.ratio) <= 60 for v in read.values()):
        return our, "confirmed in " + ", ".join(s for s, v in read.items() if v.startswith("peaks"))
    return our, ("differs where read (" + ", ".join(f"{s} {v.split(' (')[0]}" for s, v in read.items()) + ")"
                 if read else "not read") + "; " + ", ".join(s for s in t if s not in read) + \
        ": f1 below the presence rule, no trend read"


# 20-24, 34, 35: eccentricity (Figs. 13-17)

_ECC_SIGNALS = LATERAL_ALL + TORSION


@rule(20, "Sec. 3.2, Figs. 13-15: from 50 to 100 µm the amplitudes double, the waveform trend is unchanged",
      _ECC_SIGNALS, "p-p ratio 100/50 µm of every signal; ratio of every line present at both",
      "p-p ×1.8 or more", by_construction="the lines the eccentricity drives (f1, f2 and their products) scale "
      "with ρ because the model stays linear in the eccentric forces: their doubling is automatic")
def _r20(G, P):
    pr = {s: G.p2p("500_rho100", s) / G.p2p("500", s) for s in _ECC_SIGNALS}
    dbl = [s for s, v in pr.items() if v >= 1.8]
    lr = []
    for s in _ECC_SIGNALS:
        for lab in ("f1", "f2"):
            if G.present("500", s, lab) and G.present("500_rho100", s, lab):
                lr.append(G.ratio("500_rho100", "500", s, lab))
    our = "p-p ×: " + ", ".join(f"{_short(s)} {v:.2f}" for s, v in pr.items())
    our += f"; f1/f2 lines present at both (n = {len(lr)}): ×{min(lr):.2f}-{max(lr):.2f}" if lr else ""
    v = (f"p-p doubles in {len(dbl)} of {len(pr)} signals ({', '.join(dbl) or 'none'}): "
         + ("confirmed" if len(dbl) == len(pr) else "partly" if dbl else "differs")
         + "; the f1/f2 lines double: true by construction (linear in ρ)")
    return our, v


@rule(21, "Sec. 3.2: f3 increases significantly, f_t reduces with eccentricity (driving gear, x)",
      ("gear1.x", "bearing1.x"), "line ratios 100/50 µm (present at both)", "f3 > ×1.3 and f_t < ×0.9")
def _r21(G, P):
    txt, ok = [], True
    for s in ("gear1.x", "bearing1.x"):
        t3 = G.ratio_text("500_rho100", "500", s, "f3", ("50 µm", "100 µm"))
        tt = G.ratio_text("500_rho100", "500", s, "f_t", ("50 µm", "100 µm"))
        txt.append(f"{s} f3 {t3}, f_t {tt}")
        if t3.startswith("×") and tt.startswith("×"):
            ok &= G.ratio("500_rho100", "500", s, "f3") > 1.3 and G.ratio("500_rho100", "500", s, "f_t") < 0.9
        else:
            ok = False
    return "; ".join(txt) + " (50 -> 100 µm)", ("confirmed" if ok else "differs: unchanged (the bearing and torque "
                                                "lines are not driven by ρ)")


@rule(22, "Sec. 3.2: torsional rotational, f_t and f_m lines increase, even double", TORSION,
      "ratios 100/50 µm of f1, f2, f_t, f_m (present at both)", "f_t and f_m > ×1.3",
      by_construction="the rotational lines f1, f2 are driven by the eccentric forces, proportional to ρ in a model "
      "that stays close to linear in them: their doubling is automatic; f_t and f_m are not")
def _r22(G, P):
    txt, up = [], []
    for s in TORSION:
        parts = []
        for lab in ("f1", "f2", "f_t", "f_m"):
            t = G.ratio_text("500_rho100", "500", s, lab, ("50 µm", "100 µm"))
            parts.append(f"{lab} {t}")
            if lab in ("f_t", "f_m") and t.startswith("×"):
                up.append(G.ratio("500_rho100", "500", s, lab) > 1.3)
        txt.append(f"{s}: " + ", ".join(parts))
    return "; ".join(txt), ("confirmed" if up and all(up) else "the rotational lines f1, f2 double where present "
                            "(by construction: linear in ρ); f_t and f_m unchanged: differs")


@rule(23, "Figs. 16-17: the lines do not rise monotonically with eccentricity; in x the rotational lines are "
          "smallest at 60 µm", ("gear1.x", "gear2.x"), "trend over ρ = 0-100 µm of f1 and f2 in x (the trend rule)",
      "a minimum (dips) where a trend is read",
      by_construction="the eccentric forces (the f1, f2 sources) are proportional to ρ and the loaded model stays "
      "close to linear in them (row 20): the f1, f2 lines vanish at ρ = 0 and grow with ρ, they cannot have a "
      "minimum at 60 µm")
def _r23(G, P):
    out, dips, read = [], False, 0
    for s, lab in (("gear1.x", "f1"), ("gear1.x", "f2"), ("gear2.x", "f1"), ("gear2.x", "f2")):
        c = G.curve("eccentricity", f"{s}@{lab}")
        t = _trend_or_absent(G, "eccentricity", f"{s}@{lab}", "µm")
        if "no trend" in t:
            out.append(f"{s} {lab}: {t}")
            continue
        read += 1
        dips |= t.startswith("dips")
        x, y = c.present_part()
        lin = float(np.max(np.abs(y - np.polyval(np.polyfit(x, y, 1), x))) / y.max())
        out.append(f"{s} {lab} {t}, {100 * lin:.2f} % off a straight line")
    if dips:
        return "; ".join(out), "confirmed"
    return "; ".join(out), ("differs" + (f": no minimum in the {read} trends read" if read else
                                         ": no trend read by the rule (each line absent at ρ = 0, where it has no "
                                         "source)"))


@rule(24, "Figs. 16-17: f_m and f_t fluctuate little, no significant effect of eccentricity", _ECC_SIGNALS,
      "relative range (max−min)/max over ρ of f_m and f_t where present at every ρ", "< 10 % in every signal")
def _r24(G, P):
    rng, skipped = {}, []
    for s in _ECC_SIGNALS:
        for lab in ("f_m", "f_t"):
            c = G.curve("eccentricity", f"{s}@{lab}")
            if c.all_present:
                y = c.values()
                rng[f"{_short(s)} {lab}"] = (y.max() - y.min()) / y.max()
            else:
                skipped.append(f"{_short(s)} {lab}")
    worst = sorted(rng.items(), key=lambda kv: -kv[1])[:4]
    our = (f"read in {len(rng)} (signal, line) pairs; largest ranges: " + ", ".join(f"{k} {100 * v:.2f} %" for k, v in worst)
           + (f"; absent at some ρ, not read: {', '.join(skipped)}" if skipped else ""))
    return our, "confirmed" if rng and max(rng.values()) < 0.1 else "differs"


@rule(34, "Sec. 3.2: with eccentricity 2f1, 2f2, 3f2, f2 ± f1 appear; f1 becomes the main frequency in z",
      LATERAL_ALL, "named lines present at 100 µm and absent at 50 µm, in every lateral signal; main line of z",
      "any of 2f1, 2f2, 3f2, f2 ± f1 newly present")
def _r34(G, P):
    named = ("2f1", "2f2", "3f2", "f2-f1", "f2+f1")
    new_named, new_other = {}, {}
    for s in LATERAL_ALL:
        new = sorted(G.present_set("500_rho100", s) - G.present_set("500", s))
        nn = [lab for lab in new if lab in named]
        if nn:
            new_named[s] = nn
        if [lab for lab in new if lab not in named]:
            new_other[s] = [lab for lab in new if lab not in named]
    zs = ("gear1.z", "gear2.z")
    our = ("new at 100 µm, named in the sentence: " + ("; ".join(f"{s}: {', '.join(v)}" for s, v in new_named.items()) or "none")
           + "; other new lines: " + ("; ".join(f"{s}: {', '.join(v)}" for s, v in new_other.items()) or "none")
           + "; main line in z at 50 / 100 µm: " + ", ".join(f"{s} {G.main('500', s)} / {G.main('500_rho100', s)}" for s in zs))
    if new_named:       # the threshold: any named line newly present
        v = "confirmed: " + ", ".join(sorted({lab for v in new_named.values() for lab in v})) + " newly present"
    else:
        v = "differs: none of the named lines becomes present" + (
            " (other combination lines, not in the sentence, do)" if new_other else "")
    v += "; f1 main in z at 100 µm: " + ("yes" if any(G.main("500_rho100", s) == "f1" for s in zs) else "no")
    return our, v


@rule(35, "Abstract, Conclusion 3: the frequency multiplication and \"random frequency components\" become more "
          "obvious with eccentricity", LATERAL_ALL,
      "count of present named lines and of present peaks no named line explains, over the 12 lateral signals",
      "named count grows; unexplained peaks grow by > 2")
def _r35(G, P):
    n5 = sum(len(G.present_set("500", s)) for s in LATERAL_ALL)
    n10 = sum(len(G.present_set("500_rho100", s)) for s in LATERAL_ALL)
    u5 = sum(G.sig("500", s)["unexplained"] for s in LATERAL_ALL)
    u10 = sum(G.sig("500_rho100", s)["unexplained"] for s in LATERAL_ALL)
    our = f"present named lines over the 12 lateral signals: {n5} (50 µm) -> {n10} (100 µm); peaks no named line explains: {u5} -> {u10}"
    v = ("multiplication/combination lines: " + ("more (partly confirmed)" if n10 > n5 else "not more (differs)")
         + "; random components: " + ("confirmed" if u10 > u5 + 2 else "differs: none appear, the noise-free "
                                      "model's spectrum stays a set of named lines"))
    return our, v


# 25-27, 36: clearance (Figs. 18-19)

_CL_SIGNALS = LATERAL_ALL + TORSION


@rule(25, "Sec. 3.3, Figs. 18-19, Conclusion 3: the response is not sensitive to bearing clearance; it needs little "
          "attention in design", _CL_SIGNALS,
      "max/min over γ0 = 0-100 µm of every signal's p-p, and of every named line present at every γ0",
      "all < ×1.5",
      by_construction="clearance model 1 (the paper's formula as printed) sets A = A0 + γ0 and δ = S − A: the balls "
      "touch at zero displacement for any γ0, so the clearance is almost inert there; model 0's result is not by "
      "construction")
def _r25(G, P):
    parts, verd = [], []
    for cm in (0, 1):
        pp = {}
        for s in _CL_SIGNALS:
            y = G.curve("clearance", f"cm{cm}:{s}@p-p").values()
            pp[s] = y.max() / y.min()
        ln, ln_gap, skipped = {}, {}, 0
        for s in _CL_SIGNALS:
            for lab in ("f1", "f2", "f3", "f4", "f_t", "f_m", "2f1"):
                c = G.curve("clearance", f"cm{cm}:{s}@{lab}")
                if c.all_present:
                    y = c.values()
                    ln[f"{_short(s)} {lab}"] = y.max() / y.min()
                    ln_gap[f"{_short(s)} {lab}"] = y[c.x > 0].max() / y[c.x > 0].min()
                else:
                    skipped += 1
        wp = sorted(pp.items(), key=lambda kv: -kv[1])[:3]
        wl = sorted(ln.items(), key=lambda kv: -kv[1])[:3]
        parts.append(f"cm {cm}: p-p max/min, largest: " + ", ".join(f"{_short(k)} ×{v:.2f}" for k, v in wp)
                     + f"; lines present at every γ0 ({len(ln)}; {skipped} absent somewhere, not read), largest: "
                     + ", ".join(f"{k} ×{v:.3g}" for k, v in wl)
                     + "; over γ0 > 0 only (a gap at all), largest: "
                     + ", ".join(f"{k} ×{v:.3g}" for k, v in sorted(ln_gap.items(), key=lambda kv: -kv[1])[:3]))
        sens = max(list(pp.values()) + list(ln.values()))
        verd.append(f"cm {cm}: " + (("confirmed (nothing changes by ×1.5 or more)"
                                     + (", true by construction" if cm == 1 else "")) if sens < 1.5 else
                                    f"differs: up to ×{sens:.3g} (clearance changes the bearing stiffness)"))
    return "; ".join(parts), "; ".join(verd)


@rule(26, "Sec. 3.3: driven-gear f2 in x smallest at 60 µm; driving f1 in x rises then falls", ("gear2.x", "gear1.x"),
      "trends over γ0 (the trend rule)", "gear2.x f2 dips, gear1.x f1 peaks (cm 0)")
def _r26(G, P):
    parts, t0 = [], {}
    for cm in (0, 1):
        a = _trend_or_absent(G, "clearance", f"cm{cm}:gear2.x@f2", "µm")
        b = _trend_or_absent(G, "clearance", f"cm{cm}:gear1.x@f1", "µm")
        parts.append(f"cm {cm}: gear2.x f2 {a}, gear1.x f1 {b}")
        t0[cm] = (a, b)
    return "; ".join(parts), ("confirmed" if t0[0][0].startswith("dips") and t0[0][1].startswith("peaks") else "differs")


@rule(27, "Sec. 3.3 / Fig. 19: torsional amplitudes almost unchanged with clearance", TORSION,
      "max/min over γ0 of the p-p and the f_t line (present at every γ0)", "p-p max/min < 1.1 in all")
def _r27(G, P):
    parts, ok = [], True
    for cm in (0, 1):
        r = []
        for s in TORSION:
            y = G.curve("clearance", f"cm{cm}:{s}@p-p").values()
            ok &= y.max() / y.min() < 1.1
            c = G.curve("clearance", f"cm{cm}:{s}@f_t")
            ft = f"×{c.values().max() / c.values().min():.3f}" if c.all_present else "absent somewhere"
            r.append(f"{_short(s)} p-p ×{y.max() / y.min():.3f}, f_t {ft}")
        parts.append(f"cm {cm}: " + ", ".join(r))
    return "; ".join(parts) + " (max/min)", "confirmed" if ok else "differs"


@rule(36, "Sec. 3.3: 2f1 grows with clearance; the driven y amplitude rises then falls", ("gear1.x", "gear2.y"),
      "trend over γ0 of gear1.x 2f1 (the trend rule) and of gear2.y p-p", "2f1 rises; p-p peaks (cm 0)")
def _r36(G, P):
    parts, v = [], []
    for cm in (0, 1):
        a = _trend_or_absent(G, "clearance", f"cm{cm}:gear1.x@2f1", "µm")
        b = trend(G.x("clearance"), G.curve("clearance", f"cm{cm}:gear2.y@p-p"), "µm")
        parts.append(f"cm {cm}: gear1.x 2f1 {a}; gear2.y p-p {b}")
        if cm == 0:
            v.append("2f1 grows: " + ("confirmed" if a == "rises" else "not read: below the presence rule"
                                      if "absent" in a else "differs"))
            v.append("driven y rises then falls: " + ("confirmed" if b.startswith("peaks") else "differs") + " (cm 0)")
    return "; ".join(parts), "; ".join(v)


# 28-30: conclusions

@rule(28, "Conclusion 1: the axial force couples lateral and torsional vibration closely",
      GEARS + TORSION, "β = 10° against β = 0 (no axial mesh force): ratio of the torsional lines f_t, f_m in the "
      "lateral and axial signals (present in both runs)", "axial coupling: z lines fall below ×0.1; lateral: "
      "in-plane lines unchanged (×0.9-1.1) means the coupling is not the axial force's",
      by_construction="with β = 0 there is no axial mesh force, so the axial response to the mesh vanishes "
      "whatever the model's numbers")
def _r28(G, P):
    txt, lat = [], []
    for s in GEARS:
        for lab in ("f_t", "f_m"):
            t = G.ratio_text("500_beta0", "500", s, lab, ("β = 10°", "β = 0"))
            txt.append(f"{_short(s)} {lab} {t}")
            if t.startswith("×") and not s.endswith(".z"):
                lat.append(G.ratio("500_beta0", "500", s, lab))
    z = G.p2p("500_beta0", "gear1.z")
    our = "β = 10° -> 0: " + ", ".join(txt) + f"; gear1.z p-p at β = 0 {fmt(z, 'm')}"
    v = ("axial-torsional: vanishes without the axial force, true by construction; lateral-torsional: "
         + (f"unchanged without the axial force (in-plane lines ×{min(lat):.2f}-{max(lat):.2f}): differs, the "
            "coupling is the in-plane mesh force's, present for a spur pair too" if lat and all(0.9 < r < 1.1 for r in lat)
            else "changes with β: confirmed"))
    return our, v


@rule(29, "Conclusion 2: the driven shaft's rotational frequency appears in the driving shaft and vice versa",
      GEARS, "presence of f2 in gear1 x, y, z and of f1 in gear2 x, y, z (the \"appears\" rule: the sentence's "
      "\"obvious\")", "present in all six",
      by_construction="the mesh couples the two shafts, so each shaft's rotational excitation reaches the other "
      "in any coupled model; whether it is obvious (present by the rule) is what the numbers decide")
def _r29(G, P):
    wa, ma = appears(G, "500", GEARS[:3], ("f2",))
    wb, mb = appears(G, "500", GEARS[3:], ("f1",))
    our = "gear1: " + ", ".join(f"{_short(s)} {G.text('500', s, 'f2')}" for s in GEARS[:3]) + "; gear2: " + \
        ", ".join(f"{_short(s)} {G.text('500', s, 'f1')}" for s in GEARS[3:])
    word = wa if wa == wb else "partly"
    miss = {**{k: v for k, v in ma.items() if v}, **{k: v for k, v in mb.items() if v}}
    return our, word + ("" if word == "confirmed" else ": absent " + _missing_text(G, "500", miss))


@rule(30, "Conclusion 2: the bearing's variable-stiffness frequency should be avoided in design",
      ("bearing3.x", "gear2.z"), "largest present f4 value over speed and the nearest f4 crossing of the Campbell "
      "table, both clearance models", "largest within 15 r/min of an f4 crossing and > 3 × the median")
def _r30(G, P):
    parts, ok = [], []
    for tag, sw, cam in (("cm 0", "speed", "campbell"), ("cm 1", "speed_cm1", "campbell_cm1")):
        cr = [c for c in G.N[cam]["crossings"] if c["excitation"] == "f4"]
        for s in ("bearing3.x", "gear2.z"):
            c = G.curve(sw, f"{s}@f4")
            x, y = c.present_part()
            if y.size < 3:
                parts.append(f"{tag} {s} f4 present at {y.size} speeds")
                continue
            k = int(np.argmax(y))
            near = min(cr, key=lambda q: abs(q["n_in"] - x[k]), default=None)
            good = near is not None and abs(near["n_in"] - x[k]) <= 15 and y[k] > 3 * np.median(y)
            ok.append(good)
            parts.append(f"{tag} {s} f4 largest {fmt(y[k], 'm')} at {x[k]:g} r/min ({y[k] / np.median(y):.0f}× the "
                         f"median)" + (f", nearest f4 crossing {near['n_in']:.0f} r/min ({near['frequency']:.1f} Hz)"
                                       if near else ""))
    return "; ".join(parts), ("confirmed and located: the f4 resonances sit on the Campbell table's crossings"
                              if ok and all(ok) else "partly: not every f4 maximum sits on a crossing")


@rule(31, "Fig. 9 (700 r/min): f1 the main frequency of the driven gear in x, also in y and z; 2f1 more obvious",
      ("gear2.x", "gear2.y", "gear2.z"), "main line of each at 700 r/min; 2f1 ratio 700/500 (present at both)",
      "main = f1 in all three; 2f1 ratio > 1.2")
def _r31(G, P):
    gs = ("gear2.x", "gear2.y", "gear2.z")
    ok = [s for s in gs if G.main("700", s) == "f1"]
    t21 = {s: G.ratio_text("700", "500", s, "2f1", ("500", "700 r/min")) for s in gs}
    our = "700 r/min: " + "; ".join(f"{s}: {G.rank_text('700', s, 3)}" for s in gs) + "; 2f1 700/500: " + \
        ", ".join(f"{_short(s)} {t}" for s, t in t21.items())
    v = ("confirmed" if len(ok) == 3 else f"differs: f1 is the main line in {len(ok)} of 3") + "; 2f1 "
    read = {s: G.ratio("700", "500", s, "2f1") for s, t in t21.items() if t.startswith("×")}
    v += ("not read: absent (below the presence rule) at 500 or 700 r/min in all three" if not read else
          ("grows" if all(r > 1.2 for r in read.values()) else "does not grow") + f" (read in {', '.join(read)})")
    return our, v


RULES.sort(key=lambda r: r.row)


def claims(N: dict, params) -> dict:
    """Per row of the report: the claim, the signals read, the rule, its threshold, ``our`` (the result, text
    built from the numbers) and ``verdict``.  A rule that reads an absent line raises ``AbsentLineError``."""
    G = Readings(N)
    out = {}
    for r in RULES:
        try:
            our, verdict = r.fn(G, params)
        except AbsentLineError as exc:
            raise AbsentLineError(f"claims row {r.row}: {exc}") from exc
        if r.by_construction and "by construction" not in verdict:
            verdict += " (true by construction)"
        out[str(r.row)] = {"claim": r.claim, "signals": ", ".join(r.signals), "rule": r.rule,
                           "threshold": r.threshold, "by_construction": r.by_construction,
                           "our": our, "verdict": verdict}
    return out


def rules_table() -> str:
    """The rules as a markdown table (claim, signals, rule, threshold, by construction)."""
    rows = ["| # | claim | signals read | rule | threshold | true by construction |", "|---|---|---|---|---|---|"]
    for r in RULES:
        rows.append(f"| {r.row} | {r.claim} | {', '.join(r.signals)} | {r.rule} | {r.threshold} | "
                    f"{r.by_construction or '—'} |")
    return "\n".join(rows)


def rounded(node, sig: int = 5):
    """The numbers with floats to ``sig`` significant digits (numbers.json stays small and diffable)."""
    if isinstance(node, float):
        return float(f"{node:.{sig}g}") if math.isfinite(node) else None
    if isinstance(node, dict):
        return {k: rounded(v, sig) for k, v in node.items()}
    if isinstance(node, (list, tuple)):
        return [rounded(v, sig) for v in node]
    return node


def render_report(template: str, numbers: dict) -> str:
    """Replace every ``{{a/b/c}}`` by that entry of ``numbers`` (a string or a number, shown as is, .4g
    for floats).  An unknown key raises KeyError naming it (the report quotes nothing numbers.json lacks).
    ``{{presence_rule}}`` is ``hgrbs.analysis.PRESENCE_RULE``; ``{{appears_rule}}``, ``{{trend_rule}}`` and
    ``{{zero_db_rule}}`` are ``APPEARS_RULE``, ``TREND_RULE`` and ``figures.ZERO_DB_RULE`` (each stated once)."""
    def get(m):
        key = m.group(1).strip()
        if key == "presence_rule":
            return PRESENCE_RULE
        if key == "appears_rule":
            return APPEARS_RULE
        if key == "trend_rule":
            return TREND_RULE
        if key == "zero_db_rule":
            from hgrbs_tools.studies.figures import ZERO_DB_RULE
            return ZERO_DB_RULE
        node = numbers
        for part in key.split("/"):
            if isinstance(node, list):
                node = node[int(part)]
            elif part in node:
                node = node[part]
            else:
                raise KeyError(f"report placeholder {m.group(0)!r}: {part!r} is not in numbers.json")
        return f"{node:.4g}" if isinstance(node, float) else str(node)
    return re.sub(r"\{\{([^{}]+)\}\}", get, template)
