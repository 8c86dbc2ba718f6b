"""Spectral analysis of the responses: amplitude-correct spectra and line identification.

Window choice: a Hann window, scaled by its coherent gain (sum of the window), so a sinusoid of amplitude
A reads A at its bin; the mean is removed first.  Hann leaks little (sidelobes -31 dB, falling 18 dB per
octave) and its scalloping loss (up to 15 %) is removed by reading a line's amplitude as the peak of the
window-corrected spectrum near the line, with parabolic interpolation of the log-amplitude.  A flat-top
window (``window="flattop"``) reads amplitudes within 0.1 % at any frequency, at the price of resolution.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import scipy.fft
import scipy.signal


def amplitude_spectrum(x: np.ndarray, dt: float, window: str = "hann"):
    """One-sided amplitude spectrum: returns (f [Hz], amplitude in the unit of x)."""
    x = np.asarray(x, dtype=float)
    n = x.size
    w = scipy.signal.get_window(window, n, fftbins=True)
    X = scipy.fft.rfft((x - x.mean()) * w)
    amp = 2.0 * np.abs(X) / np.sum(w)
    amp[0] *= 0.5
    f = scipy.fft.rfftfreq(n, dt)
    return f, amp


def line_amplitude(f: np.ndarray, a: np.ndarray, f0: float, halfwidth_bins: int = 3) -> tuple[float, float]:
    """Amplitude and frequency of the largest peak within a few bins of f0."""
    df = f[1] - f[0]
    k0 = int(round(f0 / df))
    lo, hi = max(1, k0 - halfwidth_bins), min(a.size - 2, k0 + halfwidth_bins)
    k = lo + int(np.argmax(a[lo:hi + 1]))
    # parabolic interpolation of log amplitude (exact for a Gaussian-like main lobe)
    if 1 <= k < a.size - 1 and a[k - 1] > 0 and a[k + 1] > 0 and a[k] > 0:
        l0, l1, l2 = np.log(a[k - 1]), np.log(a[k]), np.log(a[k + 1])
        den = l0 - 2 * l1 + l2
        p = 0.5 * (l0 - l2) / den if den < 0 else 0.0
        p = float(np.clip(p, -0.5, 0.5))
        return float(np.exp(l1 - 0.25 * (l0 - l2) * p)), float((k + p) * df)
    return float(a[k]), float(k * df)


def local_floor(f: np.ndarray, a: np.ndarray, f0: float, exclude_bins: int = 6, span_hz: float = None) -> float:
    """Median amplitude around f0, excluding the line's own bins: the local spectrum floor."""
    df = f[1] - f[0]
    span = span_hz if span_hz is not None else max(10.0, 0.2 * f0)
    k0 = int(round(f0 / df))
    w = max(exclude_bins + 4, int(span / df))
    idx = np.r_[max(1, k0 - w):max(1, k0 - exclude_bins), k0 + exclude_bins + 1:min(a.size, k0 + w + 1)]
    return float(np.median(a[idx])) if idx.size else float("nan")


# ---- transient skipping ----------------------------------------------------------------------------

def skip_transient(t: np.ndarray, x: np.ndarray, t_skip: float = 0.5):
    """Drop the samples before t[0] + t_skip (the start-up transient of the lightly damped 87 Hz mode).

    Returns (t, x) views.  Raises ValueError naming ``t_skip`` when fewer than 16 samples would remain."""
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.size < 2 or x.shape[0] != t.size:
        raise ValueError(f"t and x must be 1-D of equal length >= 2; got {t.shape} and {x.shape}")
    if not np.isfinite(t_skip) or t_skip < 0:
        raise ValueError(f"t_skip = {t_skip!r} s is out of range; allowed: finite, >= 0")
    keep = t >= t[0] + t_skip - 1e-9 * max(1.0, abs(t[0]))
    if np.count_nonzero(keep) < 16:
        raise ValueError(f"t_skip = {t_skip!r} s leaves {np.count_nonzero(keep)} samples of a {t[-1] - t[0]:.6g} s "
                         f"record; allowed: t_skip < {t[-1] - t[0] - 15 * (t[1] - t[0]):.6g} s")
    return t[keep], x[keep]


def spectrum_of(t: np.ndarray, x: np.ndarray, t_skip: float = 0.5, fmax: float | None = None,
                window: str = "hann"):
    """Amplitude spectrum of the steady part of a uniformly sampled record: (f [Hz], amplitude)."""
    ts, xs = skip_transient(t, x, t_skip)
    dt = float(ts[1] - ts[0])
    f, a = amplitude_spectrum(xs, dt, window=window)
    if fmax is not None:
        keep = f <= fmax
        f, a = f[keep], a[keep]
    return f, a


def hann_line(f: np.ndarray, a: np.ndarray, f0: float, halfwidth_bins: int = 2) -> tuple[float, float]:
    """Amplitude and frequency of the largest peak within ``halfwidth_bins`` of f0, for a spectrum from
    ``amplitude_spectrum(..., window="hann")``: interpolated DFT.  Written by hand because scipy has no
    interpolated-DFT estimator.  For a tone delta bins off bin k the Hann main lobe gives
    a[k+1]/a[k] = (1 + delta)/(2 - delta) exactly, so delta = (2r - 1)/(r + 1) and the amplitude is
    a[k] (1 - delta^2)/sinc(delta): exact for an isolated line (``line_amplitude`` reads up to 4 % high
    half-way between bins)."""
    df = f[1] - f[0]
    k0 = int(round(f0 / df))
    lo, hi = max(1, k0 - halfwidth_bins), min(a.size - 2, k0 + halfwidth_bins)
    if hi < lo:
        return float("nan"), float(f0)
    k = lo + int(np.argmax(a[lo:hi + 1]))
    if a[k] <= 0:
        return 0.0, float(k * df)
    side = 1 if a[k + 1] >= a[k - 1] else -1
    r = min(1.0, a[k + side] / a[k])
    d = (2 * r - 1) / (r + 1)
    d = float(np.clip(d, 0.0, 0.5))
    amp = a[k] * (1 - d * d) / np.sinc(d)
    return float(amp), float((k + side * d) * df)


# ---- labelled line identification -----------------------------------------------------------------

# Candidate lines, in order of priority: where two candidates fall on the same frequency (with the ratio
# z1/z2 = 4 the multiples of f1 coincide with f2 and its combinations: 4 f1 = f2, 3 f1 = f2 - f1), the first
# name wins, which gives the names the paper uses.  Each entry: label, {base: multiplier} (a linear
# combination of the base frequencies f1, f2, f3, f4, f_t, f_m).
CANDIDATES: tuple[tuple[str, dict], ...] = (
    ("f1", {"f1": 1}), ("f2", {"f2": 1}), ("f3", {"f3": 1}), ("f4", {"f4": 1}), ("f_t", {"f_t": 1}),
    ("f_m", {"f_m": 1}),
    ("f2-f1", {"f2": 1, "f1": -1}), ("f2+f1", {"f2": 1, "f1": 1}), ("2f1", {"f1": 2}), ("2f2", {"f2": 2}),
    ("3f2", {"f2": 3}), ("4f2", {"f2": 4}), ("2f2-f1", {"f2": 2, "f1": -1}), ("2f2+f1", {"f2": 2, "f1": 1}),
    ("2f3", {"f3": 2}), ("2f4", {"f4": 2}), ("2f_t", {"f_t": 2}),
    ("f3-f1", {"f3": 1, "f1": -1}), ("f3+f1", {"f3": 1, "f1": 1}),
    ("f4-f2", {"f4": 1, "f2": -1}), ("f4+f2", {"f4": 1, "f2": 1}),
    ("f_t-f2", {"f_t": 1, "f2": -1}), ("f_t+f2", {"f_t": 1, "f2": 1}),
    ("f_m-f1", {"f_m": 1, "f1": -1}), ("f_m+f1", {"f_m": 1, "f1": 1}),
    ("f_m-f2", {"f_m": 1, "f2": -1}), ("f_m+f2", {"f_m": 1, "f2": 1}),
    ("f_m-2f2", {"f_m": 1, "f2": -2}), ("f_m+2f2", {"f_m": 1, "f2": 2}),
    ("f_m-f_t", {"f_m": 1, "f_t": -1}), ("f_m+f_t", {"f_m": 1, "f_t": 1}),
    ("2f_m", {"f_m": 2}),
)


def _more_candidates(named):
    """Every further combination i a + j b of two base frequencies with i in (1, 2), j in (+-1, +-2), and
    the third harmonics, after the named ones (so a named one keeps its name where they coincide).  These
    are the bearing/torque intermodulation lines the model shows (f_t - f3, f_t - 2 f3, 2 f3 + f2, ...)."""
    bases = ("f1", "f2", "f3", "f4", "f_t", "f_m")
    have = {lab for lab, _ in named}
    out = []
    for b in bases:
        lab = f"3{b}"
        if lab not in have:
            out.append((lab, {b: 3}))
    pairs = []
    for ia, a in enumerate(bases):
        for b in bases[:ia] + bases[ia + 1:]:
            for i in (1, 2):
                for j in (1, -1, 2, -2):
                    lab = f"{'' if i == 1 else i}{a}{'+' if j > 0 else '-'}{'' if abs(j) == 1 else abs(j)}{b}"
                    pairs.append((i + abs(j), lab, {a: i, b: j}))
    seen = {frozenset(c.items()) for _, c in named}
    for _, lab, combo in sorted(pairs, key=lambda x: x[0]):
        key = frozenset(combo.items())
        if lab not in have and key not in seen:
            out.append((lab, combo))
            have.add(lab)
            seen.add(key)
    return tuple(out)


CANDIDATES = CANDIDATES + _more_candidates(CANDIDATES)


def base_frequencies(params, n_in: float | None = None) -> dict[str, float]:
    """The six base excitation frequencies [Hz] named as in the paper: f1, f2, f3, f4, f_t, f_m."""
    fr = params.frequencies(n_in)
    return {k: float(fr[k]) for k in ("f1", "f2", "f3", "f4", "f_t", "f_m")}


def candidate_lines(base: dict[str, float], fmax: float = float("inf")) -> list[tuple[str, float]]:
    """(label, frequency [Hz]) of every candidate line in (0, fmax], in priority order."""
    out = []
    for label, combo in CANDIDATES:
        f = sum(base[k] * m for k, m in combo.items())
        if 0.0 < f <= fmax:
            out.append((label, float(f)))
    return out


@dataclass
class Line:
    label: str           # e.g. "f2-f1", or "peak" for a strong peak no candidate explains
    f_expected: float    # [Hz] from the parameters (nan for "peak")
    f_found: float       # [Hz] of the peak read near it (interpolated)
    amplitude: float     # in the unit of the signal (window-corrected)
    floor: float         # local spectrum floor (median around it, line bins excluded)
    ratio: float         # amplitude / floor
    present: bool        # a local maximum within 0.3 bin of f_expected, ratio >= threshold, not a sidelobe
    #                      (after ``apply_presence``: present by ``PRESENCE_RULE``)
    level_db: float = float("nan")   # dB re the signal's largest present line (set by ``apply_presence``)
    crossed: str = ""                # an ``INTERFERERS`` line within 2 bins (set by ``apply_presence``)

    def as_dict(self) -> dict:
        return asdict(self)


def identify_lines(t: np.ndarray, x: np.ndarray, params, n_in: float | None = None, t_skip: float = 0.5,
                   fmax: float = 1000.0, threshold: float = 5.0, window: str = "hann",
                   unlabelled: int = 5, only_present: bool = False,
                   natural: "np.ndarray | None" = None) -> list[Line]:
    """Name the spectral lines of a response from the parameters.

    Every candidate of ``CANDIDATES`` below ``fmax`` is looked for within 2 bins of its expected frequency
    (the peak is read with ``hann_line``, or ``line_amplitude`` for another window; its floor with
    ``local_floor``); it is ``present`` when it is a local maximum at least ``threshold`` times its local
    floor.  Candidates closer than 2 bins to a present higher-priority one share its peak and are dropped
    (the first name is kept).  The ``unlabelled``
    strongest remaining peaks (local maxima ``threshold`` above their floor, e.g. a natural frequency) are
    appended as label "peak", or "fn=<f>" when within 1.5 % of a natural frequency in ``natural`` [Hz].
    A candidate's peak must lie within 0.3 bin of its expected frequency (a line read off a neighbouring
    peak is not that line).  Lines come back sorted by frequency.
    """
    ts, xs = skip_transient(t, x, t_skip)
    dt = float(ts[1] - ts[0])
    f, a = amplitude_spectrum(xs, dt, window=window)
    base = base_frequencies(params, n_in)
    read = hann_line if window == "hann" else (lambda f_, a_, f0_, hw: line_amplitude(f_, a_, f0_, hw))
    lines = _lines_of_spectrum(f, a, base, fmax, threshold, read, unlabelled, natural)
    return [ln for ln in lines if ln.present] if only_present else lines


def _lines_of_spectrum(f, a, base, fmax, threshold, read, unlabelled, natural) -> list[Line]:
    df = float(f[1] - f[0])
    taken: list[float] = []
    lines: list[Line] = []
    for label, f0 in candidate_lines(base, min(fmax, f[-1] - 3 * df)):
        if f0 < 3 * df or any(abs(f0 - g) < 2 * df for g in taken):
            continue
        amp, ff = read(f, a, f0, 2)
        k = int(round(ff / df))
        is_max = 0 < k < a.size - 1 and a[k] >= a[k - 1] and a[k] >= a[k + 1]
        fl = local_floor(f, a, f0)
        ratio = amp / fl if fl > 0 else float("inf")
        near = abs(ff - f0) <= 0.3 * df
        present = bool(is_max and near and ratio >= threshold)
        if present:
            taken.append(f0)
        lines.append(Line(label, f0, ff, amp, fl, ratio, present))
    # a weak "line" a few bins from a strong one may be its window sidelobe: not present
    strong = sorted((ln for ln in lines if ln.present), key=lambda ln: -ln.amplitude)
    for ln in lines:
        if ln.present and _is_sidelobe(ln.f_found, ln.amplitude, strong, df):
            ln.present = False
    if unlabelled:
        band = (f > 3 * df) & (f <= fmax)
        pk, _ = scipy.signal.find_peaks(np.where(band, a, 0.0))
        pk = pk[np.argsort(a[pk])[::-1]]
        taken = [ln.f_found for ln in lines if ln.present]
        found = 0
        for k in pk:
            if found >= unlabelled:
                break
            if any(abs(f[k] - g) < 3 * df for g in taken):
                continue
            amp, ff = read(f, a, f[k], 1)
            fl = local_floor(f, a, ff)
            ratio = amp / fl if fl > 0 else float("inf")
            if ratio < threshold:
                break
            if _is_sidelobe(ff, amp, [ln for ln in lines if ln.present], df):
                continue
            label = "peak"
            if natural is not None and len(natural):
                nat = np.asarray(natural, dtype=float)
                j = int(np.argmin(np.abs(nat - ff)))
                if abs(nat[j] - ff) <= 0.015 * nat[j]:
                    label = f"fn={nat[j]:.1f}"
            lines.append(Line(label, float("nan"), ff, amp, fl, ratio, True))
            taken.append(float(f[k]))
            found += 1
    lines.sort(key=lambda ln: ln.f_found)
    return lines




def _is_sidelobe(f0: float, amp: float, strong, df: float) -> bool:
    """True when a peak of amplitude ``amp`` at f0 is below 10 x the Hann sidelobe envelope of a stronger
    line: the first sidelobe is -31.5 dB (0.027) at 2.4 bins and the envelope falls as 1/d^3."""
    for ln in strong:
        d = abs(f0 - ln.f_found) / df
        if 0.75 < d and ln.amplitude > amp and amp < 10 * 0.027 * ln.amplitude * (2.4 / max(d, 2.4)) ** 3:
            return True
    return False


def lines_table(lines: list[Line], scale: float = 1.0, unit: str = "") -> str:
    """A small text table of identified lines (amplitudes times ``scale``, labelled ``unit``); with lines
    from ``find_lines`` the level re the largest line and ``present`` are ``PRESENCE_RULE``'s."""
    rows = [f"{'line':<9} {'f_expected [Hz]':>15} {'f_found [Hz]':>12} {'amplitude [' + unit + ']':>16} "
            f"{'/floor [dB]':>11} {'re top [dB]':>11} present"]
    for ln in lines:
        fl = 20 * np.log10(ln.ratio) if ln.ratio > 0 else float("-inf")
        rows.append(f"{ln.label:<9} {ln.f_expected:>15.2f} {ln.f_found:>12.2f} {ln.amplitude * scale:>16.4g} "
                    f"{fl:>11.1f} {ln.level_db:>11.1f} {'yes' if ln.present else 'no'}"
                    + (f" (crossed by {ln.crossed})" if ln.crossed else ""))
    return "\n".join(rows)


# ---- derived signals: shaft twist and dynamic transmission error ------------------------------------

# name -> (unit, description).  The absolute angles carry the train's rigid-body rotation (the chain has
# a free mode: T_out = T1/i balances the input); the twists and the DTE are free of it.
DERIVED: dict[str, tuple[str, str]] = {
    "shaft1.twist": ("rad", "input.theta - gear1.theta (twist of the driving shaft, k_t1)"),
    "shaft2.twist": ("rad", "gear2.theta - load.theta (twist of the driven shaft, k_t2)"),
    "mesh.DTE": ("m", "r_b1 gear1.theta - r_b2 gear2.theta (dynamic transmission error along the line of action)"),
}


def derived_signal(res, name: str) -> np.ndarray:
    """A signal of a Result by name: an output, or one of ``DERIVED`` computed from the outputs
    (``mesh.DTE`` is read from the outputs when the model has it, else r_b1 theta1 - r_b2 theta2 with the
    base radii of ``res.params``)."""
    if name in res.names:
        return res[name]
    if name == "shaft1.twist":
        return res["input.theta"] - res["gear1.theta"]
    if name == "shaft2.twist":
        return res["gear2.theta"] - res["load.theta"]
    if name == "mesh.DTE":
        p = res.params
        return p.base_radius(1) * res["gear1.theta"] - p.base_radius(2) * res["gear2.theta"]
    raise ValueError(f"signal = {name!r} is neither an output nor a derived signal; allowed: an output name "
                     f"or one of {', '.join(DERIVED)}")


def signal_unit(res, name: str) -> str:
    return DERIVED[name][0] if name in DERIVED and name not in res.names else res.unit(name)


# ---- the presence rule: the one definition ``hgrbs run``, the report and the figures use -------------

FLOOR_DB = 20.0       # a line stands at least this far above its local floor ...
WITHIN_DB = 40.0      # ... and at most this far below the largest line of the same signal
PRESENCE_RULE = (f"a line is present when its peak is a local maximum within 0.3 bin of its expected frequency, "
                 f"stands at least {FLOOR_DB:g} dB over its local floor and at most {WITHIN_DB:g} dB below the "
                 f"largest present line of the same signal, and no moving torque-intermodulation line "
                 f"(|f_t - k f3|, |f_t - k f4|) lies within 2 bins of it")

# the intermodulation lines of the torque fluctuation with the ball passes: they sweep through 0 Hz as the
# speed changes (the V-shaped traces of the speed maps) and, where they pass another line, a reading at that
# line's frequency is theirs as much as its own
INTERFERERS: tuple[tuple[str, dict], ...] = tuple(
    (f"|f_t-{'' if k == 1 else k}{b}|", {"f_t": 1, b: -k}) for b in ("f3", "f4") for k in (1, 2, 3, 4))


def relevant_lines(lines: list[Line], floor_db: float = FLOOR_DB, within_db: float = WITHIN_DB) -> list[Line]:
    """The lines that are present by ``PRESENCE_RULE``: a local maximum at the expected frequency
    (``Line.present`` from ``identify_lines``) standing ``floor_db`` above the local floor AND within
    ``within_db`` of the largest such line of the signal.  A purely floor-relative rule lets a line 1e-4
    of the main one count (the floor of a noise-free simulation is numerical, 8-10 decades down)."""
    pres = [ln for ln in lines if ln.present and not ln.crossed]
    if not pres:
        return []
    top = max(ln.amplitude for ln in pres)
    return [ln for ln in pres if ln.ratio >= 10 ** (floor_db / 20) and ln.amplitude >= top * 10 ** (-within_db / 20)]


def crossing_line(base: dict[str, float], f0: float, df: float, bins: float = 2.0) -> str:
    """The label of an ``INTERFERERS`` line within ``bins`` bins of f0 (absolute frequency), '' if none."""
    for lab, combo in INTERFERERS:
        fi = abs(sum(base[k] * m for k, m in combo.items()))
        if abs(fi - f0) <= 1e-9 * max(1.0, f0):      # the line is that intermodulation line itself
            continue
        if abs(fi - f0) < bins * df:
            return lab
    return ""


def apply_presence(lines: list[Line], base: dict[str, float], df: float, floor_db: float = FLOOR_DB,
                   within_db: float = WITHIN_DB) -> list[Line]:
    """Set ``present`` of every line by ``PRESENCE_RULE`` (and ``crossed``, ``level_db``) in place; returns
    the lines.  ``level_db`` is the level re the largest present line (nan when none is present)."""
    for ln in lines:
        if not ln.label.startswith(("peak", "fn=")):
            ln.crossed = crossing_line(base, ln.f_expected, df)
    keep = {id(ln) for ln in relevant_lines(lines, floor_db, within_db)}
    pres = [ln for ln in lines if id(ln) in keep]
    top = max((ln.amplitude for ln in pres), default=float("nan"))
    for ln in lines:
        ln.present = id(ln) in keep
        ln.level_db = float(20 * np.log10(max(ln.amplitude, 1e-300) / top)) if top == top else float("nan")
    return lines


def find_lines(t: np.ndarray, x: np.ndarray, params, n_in: float | None = None, t_skip: float = 0.5,
               fmax: float = 1000.0, unlabelled: int = 3, natural=None, floor_db: float = FLOOR_DB,
               within_db: float = WITHIN_DB) -> list[Line]:
    """The lines of a response with ``present`` by ``PRESENCE_RULE``: the one call for every reader."""
    ts, xs = skip_transient(t, x, t_skip)
    f, a = amplitude_spectrum(xs, float(ts[1] - ts[0]))
    return find_lines_in_spectrum(f, a, params, n_in, fmax, unlabelled, natural, floor_db, within_db)


def find_lines_in_spectrum(f: np.ndarray, a: np.ndarray, params, n_in: float | None = None,
                           fmax: float = 1000.0, unlabelled: int = 3, natural=None, floor_db: float = FLOOR_DB,
                           within_db: float = WITHIN_DB) -> list[Line]:
    """``find_lines`` on a Hann amplitude spectrum (e.g. a sweep dataset's)."""
    base = base_frequencies(params, n_in)
    lines = _lines_of_spectrum(f, a, base, fmax, 10 ** (floor_db / 20), hann_line, unlabelled, natural)
    return apply_presence(lines, base, float(f[1] - f[0]), floor_db, within_db)


def line_reading(lines: list[Line], label: str) -> Line | None:
    """The named line of ``lines`` (None when the label was not looked for)."""
    return next((ln for ln in lines if ln.label == label), None)


# ---- order tracking ---------------------------------------------------------------------------------

def shaft_angle(t: np.ndarray, speed_rpm: np.ndarray) -> np.ndarray:
    """Shaft angle in revolutions, the trapezoidal integral of a speed signal [r/min] from t[0]."""
    t = np.asarray(t, dtype=float)
    n = np.asarray(speed_rpm, dtype=float)
    if t.ndim != 1 or n.shape != t.shape or t.size < 2:
        raise ValueError(f"t and speed_rpm must be 1-D of equal length >= 2; got {t.shape} and {n.shape}")
    if np.any(n <= 0):
        raise ValueError("speed_rpm must be > 0 throughout (the angle must increase monotonically)")
    return np.concatenate([[0.0], np.cumsum(0.5 * (n[1:] + n[:-1]) * np.diff(t))]) / 60.0


def resample_to_angle(t: np.ndarray, x: np.ndarray, speed_rpm: np.ndarray, samples_per_rev: int = 256):
    """Resample ``x(t)`` onto a uniform grid of the shaft angle integrated from ``speed_rpm``.

    Returns (revs, x_at_revs, t_at_revs): the angle grid [rev] from 0 in steps of 1/samples_per_rev, the
    signal there (cubic interpolation in time) and the times of the grid points.  An order k is then a
    tone of k cycles per revolution whatever the speed.  The caller keeps the content below
    samples_per_rev/2 orders at the lowest speed (low-pass the record first if it is not)."""
    from scipy.interpolate import CubicSpline
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if samples_per_rev < 4:
        raise ValueError(f"samples_per_rev = {samples_per_rev} is too small; allowed: >= 4")
    ang = shaft_angle(t, speed_rpm)
    revs = np.arange(0.0, ang[-1], 1.0 / samples_per_rev)
    t_at = np.interp(revs, ang, t)
    x_at = CubicSpline(t, x)(t_at)
    return revs, x_at, t_at


@dataclass
class OrderMap:
    orders: np.ndarray       # [cycles/rev], spacing 1/revs_per_window
    speed: np.ndarray        # [r/min]: speed at each window's centre angle
    time: np.ndarray         # [s]: time of each window's centre angle
    amplitude: np.ndarray    # (len(speed), len(orders)), amplitude-correct (Hann) in the unit of x


def order_map(t: np.ndarray, x: np.ndarray, speed_rpm: np.ndarray, samples_per_rev: int = 256,
              revs_per_window: float = 16.0, overlap: float = 0.5, max_order: float | None = None) -> OrderMap:
    """Order map of a run-up: short Hann windows of ``revs_per_window`` revolutions on the uniform angle
    grid (``resample_to_angle``), each an amplitude spectrum over orders (resolution 1/revs_per_window).
    ``overlap`` in [0, 1); ``max_order`` crops the order axis (default samples_per_rev/2)."""
    if not (0.0 <= overlap < 1.0):
        raise ValueError(f"overlap = {overlap!r} is out of range; allowed: [0, 1)")
    t = np.asarray(t, dtype=float)
    speed_rpm = np.asarray(speed_rpm, dtype=float)
    revs, xa, ta = resample_to_angle(t, x, speed_rpm, samples_per_rev)
    nw = int(round(revs_per_window * samples_per_rev))
    if nw < 16 or nw > revs.size:
        raise ValueError(f"revs_per_window = {revs_per_window!r} gives {nw} samples per window of a "
                         f"{revs.size}-sample angle record; allowed: 16 samples up to the record length")
    hop = max(1, int(round(nw * (1.0 - overlap))))
    starts = np.arange(0, revs.size - nw + 1, hop)
    orders = np.fft.rfftfreq(nw, 1.0 / samples_per_rev)
    keep = orders <= (max_order if max_order is not None else samples_per_rev / 2)
    amp, spd, tm = [], [], []
    for s in starts:
        _, a = amplitude_spectrum(xa[s:s + nw], 1.0 / samples_per_rev)
        amp.append(a[keep])
        # the speed at the window's centre angle: a Hann window reads a slowly varying amplitude as its
        # value at the centre of the angle window (exact for a variation linear in angle)
        tc = ta[s + nw // 2]
        spd.append(float(np.interp(tc, t, speed_rpm)))
        tm.append(tc)
    return OrderMap(orders[keep], np.array(spd), np.array(tm), np.array(amp))


def order_cuts(om: OrderMap, orders) -> dict[float, np.ndarray]:
    """Amplitude of each order in ``orders`` against the map's speeds (interpolated DFT, ``hann_line``)."""
    out = {}
    for k in orders:
        out[float(k)] = np.array([hann_line(om.orders, row, float(k), 2)[0] for row in om.amplitude])
    return out
