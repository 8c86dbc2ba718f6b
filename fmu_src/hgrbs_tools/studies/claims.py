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
      "presence of f1 and f2 in each signal", "present (the presence rule) in all six")
def _r3(G, P):
    miss = [f"{lab} in {s} ({G.level('500', s, lab):+.0f} dB)" for s in LATERAL_DRIVING for lab in ("f1", "f2")
            if not G.present("500", s, lab)]
    our = "; ".join(f"{lab}: " + ", ".join(f"{_short(s)} {G.level('500', s, lab):+.0f}" for s in LATERAL_DRIVING)
                    for lab in ("f1", "f2")) + " dB (re each signal's largest line)"
    return our, "confirmed" if not miss else "differs: absent (below the presence rule) " + ", ".join(miss)


@rule(4, "Fig. 5: f_t and f3 appear in z of the driving shaft and bearing", ("gear1.z", "bearing1.z"),
      "presence of f_t and f3", "present in both")
def _r4(G, P):
    ok = all(G.present("500", s, lab) for s in ("gear1.z", "bearing1.z") for lab in ("f_t", "f3"))
    return ("; ".join(f"{s}: {G.text('500', s, 'f3')}, {G.text('500', s, 'f_t')}" for s in ("gear1.z", "bearing1.z")),
            "confirmed" if ok else "differs")


_XY = ("gear1.x", "gear1.y", "gear2.x", "gear2.y", "bearing1.x", "bearing1.y", "bearing3.x", "bearing3.y")


@rule(5, "Figs. 5-6: f2 − f1 (25 Hz), f2 + f1 (41.7 Hz) and 2f2 appear in x and y", _XY,
      "presence of each of the three lines in each x and y signal", "each present in at least one signal")
def _r5(G, P):
    pres = {lab: [s for s in _XY if G.present("500", s, lab)] for lab in ("f2-f1", "f2+f1", "2f2")}
    best = {lab: max(G.level("500", s, lab) for s in _XY) for lab in pres}
    our = "; ".join(f"{lab}: present in {', '.join(v) if v else 'none'} (strongest {best[lab]:+.0f} dB)"
                    for lab, v in pres.items())
    v = ("confirmed" if all(pres.values()) else ("partly: " if any(pres.values()) else "differs: ")
         + "the combination lines need a nonlinearity (contact loss) the loaded model does not reach")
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


@rule(8, "Fig. 6: f4 and f_t in the driven bearing (x)", ("bearing3.x",), "presence of f4 and f_t",
      "both present")
def _r8(G, P):
    ok = all(G.present("500", "bearing3.x", lab) for lab in ("f4", "f_t"))
    return (f"bearing3.x: {G.text('500', 'bearing3.x', 'f4')}, {G.text('500', 'bearing3.x', 'f_t')}",
            "confirmed" if ok else "differs")


@rule(9, "Fig. 7: driving-gear torsion positive, driven negative", ("shaft1.twist", "shaft2.twist", "mesh.DTE"),
      "sign of the mean twists", "opposite signs")
def _r9(G, P):
    m1, m2 = G.sig("500", "shaft1.twist")["mean"], G.sig("500", "shaft2.twist")["mean"]
    return (f"mean shaft1.twist {fmt(m1, 'rad')}, shaft2.twist {fmt(m2, 'rad')}, mesh.DTE "
            f"{fmt(G.sig('500', 'mesh.DTE')['mean'], 'm')}",
            "confirmed" if (m1 > 0) != (m2 > 0) else "differs: both shafts twist in the sense of the torque they "
            "carry (a sign convention: the paper's sign comes from its choice of meshing direction)")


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


def _trend_or_absent(G, sweep, key, unit="r/min"):
    """The trend of a sweep curve, read from its present points only: when the line is present at both ends
    and at >= 75 % of the points (the absent ones named and left out), else no trend."""
    c = G.curve(sweep, key)
    if c.all_present:
        return trend(c.x, c, unit)
    if c.present[0] and c.present[-1] and c.present.mean() >= 0.75:
        x, y = c.present_part()
        return trend(x, y, unit) + f" ({c.absent_text(unit)}: left out)"
    return c.absent_text(unit) + ": no trend read"


@rule(15, "Fig. 11: f_m decreases then increases with speed, minimum near 650 r/min (x, y, z)", GEARS,
      "trend of the f_m line over the 31 speeds (present at every speed)", "a minimum in 600-700 r/min in >= 4 of 6")
def _r15(G, P):
    tr = {s: _trend_or_absent(G, "speed", f"{s}@f_m") for s in GEARS}
    ok = sum(t.startswith("dips") and 600 <= _at(t) <= 700 for t in tr.values())
    return ("f_m line: " + "; ".join(f"{s} {t}" for s, t in tr.items()),
            "confirmed" if ok >= 4 else "differs in trend (not only in location): the f_m line follows the mesh "
            "excitation e_r ω² and the bearing-mass modes it crosses (Campbell table), not a dip at 650 r/min")


def _speed_trend(G, signal, line):
    """(text, trend) of ``signal``'s ``line`` over the speed sweep: first and last value and the trend, or
    (the refusal, None) when the line is below the presence rule."""
    c = G.curve("speed", f"{signal}@{line}")
    t = _trend_or_absent(G, "speed", f"{signal}@{line}")
    if "no trend" in t:
        return t, None
    return f"{signal} {line} {fmt(c.y[0], 'm')} ({c.x[0]:g}) -> {fmt(c.y[-1], 'm')} ({c.x[-1]:g}): {t}", t


@rule(16, "Fig. 11: f1 in x decreases then increases, minimum at 500 r/min", ("gear1.x",),
      "trend of gear1.x f1 over speed", "a minimum (dips)")
def _r16(G, P):
    text, t = _speed_trend(G, "gear1.x", "f1")
    if t is None:
        return text, "not read: the line is below the presence rule"
    return (text, "confirmed" if t.startswith("dips") else "differs: the eccentric load m ρ ω² grows with n² and no "
            "mode is near f1")


@rule(17, "Fig. 11: f2 in y peaks at 500 r/min", ("gear1.y",), "trend of gear1.y f2 over speed",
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
      ("gear2.theta", "shaft2.twist"), "trend of f2 over speed in the driven gear's angle and the driven twist",
      "a minimum within 60 r/min of 600")
def _r19(G, P):
    t_th = _trend_or_absent(G, "speed", "gear2.theta@f2")
    t_tw = _trend_or_absent(G, "speed", "shaft2.twist@f2")
    f_ar = math.sqrt(P["shaft2.k_t"] / P["load.J"]) / (2 * math.pi)
    n_ar = 60 * f_ar / P.ratio
    our = (f"gear2.theta f2 (the paper's absolute angle θ2): {t_th}; shaft2.twist f2: {t_tw}; the load's "
           f"antiresonance √(k_t2/J_l)/2π = {f_ar:.1f} Hz puts f2 on it at n_in = {n_ar:.0f} r/min")
    if t_th.startswith("dips"):
        nmin = _at(t_th)
        v = (f"shape confirmed in gear2.theta, minimum at {nmin:g} instead of 600 r/min"
             + ("" if abs(nmin - 600) <= 60 else " (location differs)"))
    else:
        v = "differs"
    return our, v + "; the agreement is the load's antiresonance (a coincidence of reconstructed k_t2 and J_l)" \
        + ("" if t_tw.startswith("dips") else ", and the twist shows no dip")


@rule(32, "Fig. 11: driven x f2 peaks at n2 = 2000 r/min, driven z f1 peaks at n2 = 2600, driving z f2 peaks at "
          "n1 = 650", ("gear2.x", "gear2.z", "gear1.z"), "speed of the largest value (line present at every speed)",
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


@rule(33, "Fig. 12: the torsional f1 line peaks at n2 = 2400 r/min", ("shaft1.twist", "shaft2.twist", "mesh.DTE"),
      "trend of f1 over speed", "a peak in shaft1.twist")
def _r33(G, P):
    t = {s: _trend_or_absent(G, "speed", f"{s}@f1") for s in ("shaft1.twist", "shaft2.twist", "mesh.DTE")}
    our = "; ".join(f"{s} f1 {v}" for s, v in t.items()) + f" (paper: peak at n2 = 2400, n_in = {2400 / P.ratio:g})"
    read = {s: v for s, v in t.items() if "no trend" not in v}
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
      "ratios 100/50 µm of f1, f2, f_t, f_m (present at both)", "f_t and f_m > ×1.3")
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
          "smallest at 60 µm", ("gear1.x", "gear2.x"), "trend over ρ = 0-100 µm of f1 and f2 in x (present points)",
      "a minimum (dips)")
def _r23(G, P):
    out, dips = [], False
    for s, lab in (("gear1.x", "f1"), ("gear1.x", "f2"), ("gear2.x", "f1"), ("gear2.x", "f2")):
        c = G.curve("eccentricity", f"{s}@{lab}")
        x, y = c.present_part()
        if y.size < 3:
            out.append(f"{s} {lab} present at {y.size} of {c.x.size} ρ")
            continue
        t = trend(x, y, "µm")
        dips |= t.startswith("dips")
        lin = float(np.max(np.abs(y - np.polyval(np.polyfit(x, y, 1), x))) / y.max())
        out.append(f"{s} {lab} {t} over the {y.size} ρ where present ({x[0]:g}-{x[-1]:g} µm), {100 * lin:.2f} % "
                   "off a straight line")
    return "; ".join(out), ("confirmed" if dips else "differs: the eccentric forces are linear in ρ and no contact "
                            "is lost")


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
    if new_named:
        v = "partly confirmed: " + ", ".join(sorted({lab for v in new_named.values() for lab in v})) + " newly present"
    elif new_other:
        v = "partly: none of the named lines becomes present, other combination lines do"
    else:
        v = "differs: no line becomes present"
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
      "all < ×1.5")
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
        verd.append(f"cm {cm}: " + ("confirmed (nothing changes by ×1.5 or more)" if sens < 1.5 else
                                    f"differs: up to ×{sens:.3g} (clearance changes the bearing stiffness)"))
    return "; ".join(parts), "; ".join(verd)


@rule(26, "Sec. 3.3: driven-gear f2 in x smallest at 60 µm; driving f1 in x rises then falls", ("gear2.x", "gear1.x"),
      "trends over γ0 (present at every γ0)", "gear2.x f2 dips, gear1.x f1 peaks (cm 0)")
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
      "trend over γ0 of gear1.x 2f1 (present at every γ0) and of gear2.y p-p", "2f1 rises; p-p peaks (cm 0)")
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
    our = f"β = 10° -> 0: " + ", ".join(txt) + f"; gear1.z p-p at β = 0 {fmt(z, 'm')}"
    v = ("axial-torsional: vanishes without the axial force, true by construction; lateral-torsional: "
         + (f"unchanged without the axial force (in-plane lines ×{min(lat):.2f}-{max(lat):.2f}): differs, the "
            "coupling is the in-plane mesh force's, present for a spur pair too" if lat and all(0.9 < r < 1.1 for r in lat)
            else "changes with β: confirmed"))
    return our, v


@rule(29, "Conclusion 2: the driven shaft's rotational frequency appears in the driving shaft and vice versa",
      GEARS, "presence of f2 in gear1 x, y, z and of f1 in gear2 x, y, z", "present in at least one of each")
def _r29(G, P):
    a = [s for s in GEARS[:3] if G.present("500", s, "f2")]
    b = [s for s in GEARS[3:] if G.present("500", s, "f1")]
    our = "gear1: " + ", ".join(f"{_short(s)} {G.text('500', s, 'f2')}" for s in GEARS[:3]) + "; gear2: " + \
        ", ".join(f"{_short(s)} {G.text('500', s, 'f1')}" for s in GEARS[3:])
    return our, ("confirmed" if a and b else "partly: f2 is in the driving shaft, f1 is below the presence rule in "
                 "the driven gear" if a else "differs")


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
    ``{{presence_rule}}`` is ``hgrbs.analysis.PRESENCE_RULE``."""
    def get(m):
        key = m.group(1).strip()
        if key == "presence_rule":
            return PRESENCE_RULE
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
