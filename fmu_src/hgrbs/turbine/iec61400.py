"""IEC 61400-1 ed. 4 (2019), the wind conditions this project uses, in one place: the turbine classes, the normal
turbulence model (NTM), the Kaimal spectrum, the extreme operating gust (EOG), the Rayleigh/Weibull wind speed
distribution and the design lifetime.  The wind model, the design load cases and the life all import it."""
from __future__ import annotations

import math

import numpy as np

from ..errors import ParameterError

V_REF = {"I": 50.0, "II": 42.5, "III": 37.5}
"""[m/s] reference wind speed of a turbine class (Table 1); V_ave = 0.2 V_ref (6.3.2.1)."""
I_REF = {"A+": 0.18, "A": 0.16, "B": 0.14, "C": 0.12}
"""Reference turbulence intensity of a turbulence category (Table 1)."""
DESIGN_YEARS = 20.0          # 6.2: a design lifetime of at least 20 years
DLC12_SEEDS = 6              # 7.5.3: at least six 10-min turbulent seeds per wind bin (DLC 1.2)
RECORD = 600.0               # [s] the 10-minute record
EOG_T = 10.5                 # [s] the EOG's duration (6.3.3.2)


def turbine_class(name: str) -> tuple[float, float]:
    """(V_ref, I_ref) of a class name such as 'IIA' (class I, II, III and category A+, A, B, C)."""
    m = __import__("re").fullmatch(r"(III|II|I)(A\+|A|B|C)", str(name).strip())
    if not m:
        raise ParameterError("iec_class", name, "a class I, II or III and a category A+, A, B or C, e.g. 'IIA'")
    return V_REF[m.group(1)], I_REF[m.group(2)]


def ntm_sigma(v_hub: float, i_ref: float) -> float:
    """Normal turbulence model (6.3.2.3): sigma_1 = I_ref (0.75 V_hub + 5.6 m/s); 0 for I_ref <= 0."""
    return i_ref * (0.75 * v_hub + 5.6) if i_ref > 0.0 else 0.0


def kaimal_length(z_hub: float) -> float:
    """Kaimal integral length of the longitudinal component, 8.1 Lambda_1 with Lambda_1 = 0.7 min(z, 60 m)
    (6.3.1, Annex C: 340.2 m at hub heights of 60 m and above)."""
    return 8.1 * turbulence_scale(z_hub)


def turbulence_scale(z_hub: float) -> float:
    """The turbulence scale parameter Lambda_1 = 0.7 min(z_hub, 60 m) (6.3.1)."""
    return 0.7 * min(z_hub, 60.0)


def kaimal_psd(f, sigma: float, v_hub: float, z_hub: float):
    """One-sided Kaimal spectrum of the longitudinal component [m2/s2/Hz] (Annex C)."""
    L = kaimal_length(z_hub)
    f = np.asarray(f, dtype=float)
    return sigma ** 2 * 4.0 * L / v_hub / (1.0 + 6.0 * f * L / v_hub) ** (5.0 / 3.0)


def eog_magnitude(v_hub: float, v_ref: float, i_ref: float, rotor_diameter: float, z_hub: float) -> float:
    """The EOG's magnitude at hub height (6.3.3.2): V_gust = min(1.35 (V_e1 - V_hub), 3.3 sigma_1 /
    (1 + 0.1 D / Lambda_1)), V_e1 = 0.8 V_e50 = 0.8 x 1.4 V_ref."""
    v_e1 = 0.8 * 1.4 * v_ref
    return min(1.35 * (v_e1 - v_hub),
               3.3 * ntm_sigma(v_hub, i_ref) / (1.0 + 0.1 * rotor_diameter / turbulence_scale(z_hub)))


def eog_shape(tau: float, v_gust: float, T: float = EOG_T) -> float:
    """The EOG's departure from the mean at time tau after its start (6.3.3.2, eq. 17):
    -0.37 V_gust sin(3 pi tau / T) (1 - cos(2 pi tau / T)) for 0 <= tau <= T, else 0."""
    if v_gust == 0.0 or tau < 0.0 or tau > T:
        return 0.0
    return -0.37 * v_gust * math.sin(3 * math.pi * tau / T) * (1.0 - math.cos(2 * math.pi * tau / T))


def rayleigh(v_ref: float) -> tuple[float, float]:
    """(k, C) of the normal wind speed distribution at hub height (6.3.2.2, eq. 8): the Rayleigh distribution
    P_R(V) = 1 - exp(-pi (V / (2 V_ave))^2), V_ave = 0.2 V_ref: a Weibull of shape 2 and scale 2 V_ave / sqrt(pi)."""
    v_ave = 0.2 * v_ref
    return 2.0, 2.0 * v_ave / math.sqrt(math.pi)


def weibull_cdf(v, k: float, C: float):
    """P(V < v) of a Weibull distribution of shape ``k`` and scale ``C`` [m/s]."""
    if not (k > 0.0 and math.isfinite(k)):
        raise ParameterError("Weibull shape k", k, "> 0 (IEC 61400-1 Rayleigh: k = 2)")
    if not (C > 0.0 and math.isfinite(C)):
        raise ParameterError("Weibull scale C", C, "> 0 m/s")
    return 1.0 - np.exp(-(np.maximum(np.asarray(v, dtype=float), 0.0) / C) ** k)
