"""Campbell diagram: the natural frequencies of the linearisation about the static equilibrium against the
input speed, with the excitation lines (f1, f2, f3, f4, f_t, f_m and harmonics) and their crossings.

It answers the paper's design advice (Conclusion 2: "the effect of the variable stiffness frequency of the
bearings should be avoided"): at which speeds does a bearing's ball-pass (variable-compliance) frequency
f3 or f4, or a harmonic of it, meet a natural frequency?

    >>> c = campbell(np.arange(300, 901, 20))
    >>> c.crossings_table(only=("f3", "2f3", "f4", "2f4"))
    >>> c.plot("campbell.png")

Crossings are computed between the sampled speeds: on each speed interval the mode frequency is taken
linear (it is nearly constant: the model has no gyroscopic terms, speed enters only through the cage
angles of the linearisation) and the excitation line is exactly linear in speed (except f_t, a constant),
so the crossing is the root of a linear function; it is kept when it lies in the interval.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hgrbs.params import ParameterError, Parameters
from hgrbs_tools.common.plotting import _plt  # noqa: F401

# excitation lines: label -> (base, harmonic); frequencies proportional to speed except f_t
EXCITATIONS: tuple[tuple[str, str, int], ...] = (
    ("f1", "f1", 1), ("2f1", "f1", 2), ("f2", "f2", 1), ("2f2", "f2", 2), ("3f2", "f2", 3),
    ("f3", "f3", 1), ("2f3", "f3", 2), ("3f3", "f3", 3), ("f4", "f4", 1), ("2f4", "f4", 2), ("3f4", "f4", 3),
    ("f_t", "f_t", 1), ("2f_t", "f_t", 2), ("f_m", "f_m", 1), ("2f_m", "f_m", 2),
)
BEARING_LINES = ("f3", "2f3", "3f3", "f4", "2f4", "3f4")


def excitation_frequency(params: Parameters, label: str, n_in) -> np.ndarray:
    """Frequency [Hz] of one excitation line at input speed(s) n_in [rpm]."""
    for lab, base, k in EXCITATIONS:
        if lab == label:
            n = np.atleast_1d(np.asarray(n_in, dtype=float))
            return np.array([k * params.frequencies(float(v))[base] for v in n]).reshape(np.shape(n_in))
    raise ParameterError("excitation", label, "one of " + ", ".join(e[0] for e in EXCITATIONS),
                         reason="not an excitation line")


@dataclass
class Crossing:
    excitation: str     # e.g. "f3"
    mode: int           # index into the ascending natural frequencies
    n_in: float         # input speed of the crossing [rpm]
    frequency: float    # [Hz]
    dofs: tuple = ()    # the mode's dominant DOFs at the nearest sampled speed


@dataclass
class Campbell:
    speeds: np.ndarray              # [rpm]
    natural: np.ndarray             # (len(speeds), n_modes) [Hz], rigid-body mode left out
    mode_index: np.ndarray          # index of each column in Modes.frequencies
    dofs: list = field(default_factory=list)       # per column: dominant DOFs at the middle speed
    params: Parameters = None
    crossings: list = field(default_factory=list)

    def excitation(self, label: str, n=None) -> np.ndarray:
        return excitation_frequency(self.params, label, self.speeds if n is None else n)

    def find_crossings(self, labels=None) -> list[Crossing]:
        labels = [e[0] for e in EXCITATIONS] if labels is None else list(labels)
        out = []
        n = self.speeds
        for lab in labels:
            e = self.excitation(lab)
            for j in range(self.natural.shape[1]):
                g = self.natural[:, j] - e
                for k in range(n.size - 1):
                    g0, g1 = g[k], g[k + 1]
                    if g0 == 0.0:
                        s = 0.0
                    elif g0 * g1 < 0.0:
                        s = g0 / (g0 - g1)
                    else:
                        continue
                    nc = n[k] + s * (n[k + 1] - n[k])
                    fc = self.natural[k, j] + s * (self.natural[k + 1, j] - self.natural[k, j])
                    out.append(Crossing(lab, int(self.mode_index[j]), float(nc), float(fc),
                                        tuple(self.dofs[j]) if self.dofs else ()))
                if g[-1] == 0.0:
                    out.append(Crossing(lab, int(self.mode_index[j]), float(n[-1]), float(self.natural[-1, j]),
                                        tuple(self.dofs[j]) if self.dofs else ()))
        out.sort(key=lambda c: (c.excitation, c.n_in))
        return out

    def crossings_table(self, only=None) -> str:
        rows = [f"{'excitation':<10} {'n_in [r/min]':>12} {'f [Hz]':>9} {'mode':>5}  dominant DOFs"]
        for c in self.crossings:
            if only is None or c.excitation in only:
                rows.append(f"{c.excitation:<10} {c.n_in:>12.1f} {c.frequency:>9.1f} {c.mode:>5}  "
                            + ", ".join(c.dofs))
        return "\n".join(rows)

    def plot(self, path, fmax: float | None = None, labels=None, title: str = "", fmin: float = 4.0):
        """The diagram on a log frequency axis from ``fmin`` to ``fmax`` (default: the highest speed's
        mesh frequency + 10 %, at least 2 kHz, so every f_m crossing shows), 17 cm wide (the journal
        standard of ``plotting.save_figure``; no title: the caption is the report's).  Mode labels sit in
        the right margin, spread so that none collide; each excitation line is labelled on the line itself,
        inside the axes.  Crossings: open circles, bearing-line crossings filled."""
        from hgrbs_tools.studies.figures import LINE_COLORS, series_style
        from hgrbs_tools.common.plotting import journal_figure, line_symbol, plain_ticks, save_figure, spread, symbol
        if fmax is None:
            fmax = max(2000.0, 1.1 * float(self.excitation("f_m", np.array([self.speeds[-1]]))[0]))
        labels = [e[0] for e in EXCITATIONS] if labels is None else list(labels)
        H = 13.0
        fig, ax = journal_figure(H)
        lf0, lf1 = math.log10(fmin), math.log10(fmax)
        gap = 0.038 * (lf1 - lf0)             # an 8 pt label's height in log10 units on this axis
        right = []
        for j in range(self.natural.shape[1]):
            fj = self.natural[:, j]
            if np.nanmin(fj) <= fmax:
                ax.plot(self.speeds, fj, color="k", lw=0.8)
                right.append((math.log10(fj[-1]), f"{fj[-1]:.1f} Hz ({', '.join(symbol(d) for d in self.dofs[j][:2])})"
                              if self.dofs else f"{fj[-1]:.1f} Hz", "k"))
        nn = np.linspace(self.speeds[0], self.speeds[-1], 300)
        placed = []
        for q, lab in enumerate(labels):
            base = next(e[1] for e in EXCITATIONS if e[0] == lab)
            col = LINE_COLORS.get(base, "0.3")
            e = self.excitation(lab, nn)
            if e.min() > fmax:
                continue
            # a marker per base line besides the colour: the lines tell apart in greyscale too
            ax.plot(nn, e, lw=0.8, ls="-" if lab == base else "--", **{**series_style(base, nn.size), "color": col})
            inside = np.nonzero((e >= fmin * 1.15) & (e <= fmax / 1.15))[0]
            if inside.size == 0:
                continue
            # the label on the line, at a fraction of its visible run that differs from line to line
            for frac in (0.85, 0.6, 0.35, 0.15, 0.95):
                k = inside[int(frac * (inside.size - 1))]
                xy = (nn[k], e[k])
                if all(abs(xy[0] - x2) > 0.09 * (nn[-1] - nn[0]) or abs(math.log10(xy[1] / y2)) > gap
                       for x2, y2 in placed):
                    break
            placed.append(xy)
            ax.text(xy[0], xy[1], line_symbol(lab), color=col, fontsize=8, ha="center", va="center",
                    bbox=dict(boxstyle="square,pad=0.08", fc="white", ec="none", alpha=0.9), zorder=4)
        cr = [c for c in self.crossings if c.excitation in labels and fmin <= c.frequency <= fmax]
        bear = [c for c in cr if c.excitation in BEARING_LINES]
        other = [c for c in cr if c.excitation not in BEARING_LINES]
        if other:
            ax.plot([c.n_in for c in other], [c.frequency for c in other], "o", mfc="none", mec="0.3", ms=4,
                    mew=0.7, label="an excitation line meets a mode")
        if bear:
            ax.plot([c.n_in for c in bear], [c.frequency for c in bear], "o", color="#D55E00", ms=4,
                    label="a ball-pass line ($f_3$, $f_4$, harmonics) meets a mode")
        ax.set_xlim(self.speeds[0], self.speeds[-1])
        ax.set_yscale("log")
        ax.set_ylim(fmin, fmax)
        plain_ticks(ax, "y")
        if right:
            pos = spread([r[0] for r in right], gap, lf0 + gap / 2, lf1 - gap / 2)
            for (want, text, col), y in zip(right, pos):
                ax.annotate(text, xy=(1.0, 10 ** want), xycoords=("axes fraction", "data"),
                            xytext=(1.03, 10 ** y), textcoords=("axes fraction", "data"), fontsize=8,
                            color=col, va="center", ha="left", annotation_clip=False,
                            arrowprops=dict(arrowstyle="-", color=col, lw=0.4, shrinkA=0, shrinkB=0))
        ax.set_xlabel(f"{symbol('n_in')} [r/min]")
        ax.set_ylabel("frequency [Hz]")
        ax.grid(alpha=0.3, which="major", lw=0.4)
        ax.legend(loc="upper left", bbox_to_anchor=(0.0, -0.08), ncol=1, frameon=False)
        fig.subplots_adjust(left=0.08, right=0.66, top=0.98, bottom=0.17)
        save_figure(fig, path)
        import matplotlib.pyplot as plt
        plt.close(fig)
        return path


def natural_frequencies(params: Parameters, n_in: float, fmax: float = math.inf, T_in: float | None = None):
    """(frequencies [Hz] of the flexible modes, their indices, dominant DOFs) at one speed, linearised at
    the static state under ``T_in`` [N.m] (default: the parameters' input torque)."""
    from hgrbs.model import GearStage
    m = GearStage(params)
    u = m.inputs(n_in=float(n_in)) if T_in is None else m.inputs(n_in=float(n_in), T_in=float(T_in))
    modes = m.linearize(m.static_equilibrium(u))
    idx = np.nonzero((modes.frequencies > 1.0) & (modes.frequencies <= fmax))[0]
    return modes.frequencies[idx], idx, [modes.dominant_dofs(int(k)) for k in idx]


def campbell(speeds, params: Parameters | None = None, fmax: float = 2500.0, labels=None,
             progress: bool = False, torque=None) -> Campbell:
    """Linearise at every speed of ``speeds`` [rpm] and find the crossings of the excitation lines.

    ``torque``: a function n_in [r/min] -> input torque [N.m] giving the operating point at each speed (e.g.
    a run-up's load law: the bearings' contact stiffness follows the load); default the parameters' T_in.

    Modes are tracked by their rank in frequency (no veering analysis: with nearly constant natural
    frequencies the ranks do not swap).  ``fmax`` [Hz] limits the modes kept (the rigid-body mode is
    always left out)."""
    params = params if params is not None else Parameters()
    speeds = np.asarray(sorted(float(v) for v in speeds))
    if speeds.size < 2 or speeds[0] <= 0:
        raise ParameterError("speeds", list(speeds), "two or more speeds > 0 r/min", reason="too few or not > 0")
    rows, idx0, dofs = [], None, []
    it = speeds
    if progress:
        from tqdm import tqdm
        it = tqdm(speeds, desc="campbell", unit="speed")
    for n in it:
        fr, idx, d = natural_frequencies(params, n, T_in=None if torque is None else torque(float(n)))
        if idx0 is None:
            idx0 = idx
        rows.append(fr[:idx0.size] if fr.size >= idx0.size else np.r_[fr, np.full(idx0.size - fr.size, np.nan)])
        if n == speeds[speeds.size // 2] or not dofs:
            dofs = d
    nat = np.array(rows)
    keep = np.nanmin(nat, axis=0) <= fmax
    c = Campbell(speeds, nat[:, keep], idx0[keep], [dd for dd, k in zip(dofs, keep) if k], params)
    c.crossings = c.find_crossings(labels)
    return c
