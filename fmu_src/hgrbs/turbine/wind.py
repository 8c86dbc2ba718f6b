"""The wind at the rotor: the mean, IEC 61400-1 turbulence (pyconturb) and the extreme operating gust."""
from __future__ import annotations

import functools

import numpy as np

from .iec61400 import eog_shape, ntm_sigma
from .parameters import WIND_PARAMS, check_params


class Wind:
    """Hub-height wind speed: mean + IEC 61400-1 turbulence + the IEC extreme operating gust.

    The turbulence is pyconturb's (Rinker, DTU: the Veers method with IEC 61400-1 models): the Kaimal spectrum of
    the longitudinal component at the hub point, its standard deviation the normal turbulence model's
    sigma_1 = i_ref (0.75 v_mean + 5.6), seeded (``seed``).  One series of ``T_turb`` s sampled every ``dt_turb``
    is made when the object is built; pyconturb's synthesis is a sum of harmonics of 1 / T_turb, so the series is
    periodic and continues past T_turb by repeating (continuously).  Between samples it is linearly
    interpolated, so ``speed(t)`` is a pure function of t: the same seed gives the same wind on any
    communication step.  The hub point (not a rotor average) is used: it is what the IEC class's sigma_1 is
    defined for, and it is conservative for drivetrain loads (a rotor average lowers the variance)."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(WIND_PARAMS, params, "Wind")
        self.sigma = ntm_sigma(p["v_mean"], p["i_ref"])
        self._u = None
        if self.sigma > 0.0 and p["v_mean"] > 0.0:
            self._u = _pyconturb_series(p["v_mean"], self.sigma, p["z_hub"], p["T_turb"], p["dt_turb"],
                                        int(p["seed"]))

    def turbulence(self, t: float) -> float:
        u = self._u
        if u is None:
            return 0.0
        n = len(u)
        x = (max(t, 0.0) / self.p["dt_turb"]) % n
        k = int(x)
        w = x - k
        return (1.0 - w) * u[k % n] + w * u[(k + 1) % n]

    def gust(self, t: float) -> float:
        p = self.p
        return eog_shape(t - p["gust_t0"], p["gust_V"], p["gust_T"])

    def speed(self, t: float) -> float:
        return max(0.0, self.p["v_mean"] + self.turbulence(t) + self.gust(t))


@functools.lru_cache(maxsize=32)
def _pyconturb_series(v_mean: float, sigma: float, z_hub: float, T: float, dt: float, seed: int) -> np.ndarray:
    """The turbulent part u(t_k) - v_mean at t_k = k dt, k < T/dt, of pyconturb's Kaimal turbulence at the
    hub point (cached: the same parameters give the same array)."""
    import contextlib
    import io
    import warnings
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")          # pyconturb's pandas deprecation warnings, not the host's business
        from pyconturb import gen_turb
        from pyconturb._utils import gen_spat_grid
        from pyconturb.sig_models import constant_sig
        from pyconturb.spectral_models import kaimal_spectrum
        from pyconturb.wind_profiles import constant_profile
        spat = gen_spat_grid(0.0, float(z_hub), comps=[0])
        nt = int(round(T / dt))
        # pyconturb seeds numpy's GLOBAL generator (np.random.seed): the caller's global state is restored
        saved = np.random.get_state()
        try:
            df = gen_turb(spat, T=float(T), nt=nt, wsp_func=constant_profile, sig_func=constant_sig,
                          spec_func=kaimal_spectrum, seed=int(seed), u_ref=float(v_mean), sig_vals=[float(sigma)],
                          comps=[0], z_ref=float(z_hub))
        finally:
            np.random.set_state(saved)
    u = np.ascontiguousarray(df.to_numpy()[:, 0], dtype=float) - v_mean
    u.setflags(write=False)
    return u
