"""The wind at the rotor: the mean, IEC 61400-1 turbulence (pyconturb) and the extreme operating gust."""
from __future__ import annotations

import functools

import numpy as np

from .iec61400 import eog_shape, ntm_sigma
from .parameters import WIND_PARAMS, check_params


class Wind:
    """Wind speed at the rotor: mean + IEC 61400-1 turbulence + the IEC extreme operating gust.

    The turbulence is pyconturb's (Rinker, DTU: the Veers method with IEC 61400-1 models): the Kaimal spectrum of
    the longitudinal component, its standard deviation the normal turbulence model's
    sigma_1 = i_ref (0.75 v_mean + 5.6) at every point, seeded (``seed``).  ``field`` says where:

    - 0: the hub point (what the IEC class's sigma_1 is defined for);
    - 1 (default): the rotor-effective wind, the average over the rotor disc (radius ``R_disc``) of a field of
      24 points, one per equal-area cell (3 rings x 8 sectors, each at its cell's equal-area radius and middle
      azimuth, the rings staggered), with pyconturb's IEC 61400-1 coherence between them and the power-law mean
      profile (``shear``, the IEC normal wind profile's 0.2) about the hub.  Why the plain area average: the
      rotor's aerodynamic power is the disc integral of the local power flux, and for a rotor near its design
      (uniform) induction every unit of disc area contributes alike, so to first order in u'/U the wind that
      gives the rotor's power and torque is the area-weighted mean of u.  It lowers the variance at the rotor
      against the hub point (the small eddies do not cover the disc), as the rotor does.  Not modelled: the
      blades' rotational sampling of the field (the 3P content) and the tower's shadow.

    One series of ``T_turb`` s sampled every ``dt_turb`` is made when the object is built; pyconturb's synthesis
    is a sum of harmonics of 1 / T_turb, so the series is periodic and continues past T_turb by repeating
    (continuously).  Between samples it is linearly interpolated, so ``speed(t)`` is a pure function of t: the
    same seed gives the same wind on any communication step."""

    def __init__(self, params: dict | None = None):
        self.p = p = check_params(WIND_PARAMS, params, "Wind")
        self.sigma = ntm_sigma(p["v_mean"], p["i_ref"])
        self._u = None
        if self.sigma > 0.0 and p["v_mean"] > 0.0:
            disc = (float(p["R_disc"]), float(p["shear"])) if int(p["field"]) == 1 else None
            self._u = _pyconturb_series(p["v_mean"], self.sigma, p["z_hub"], p["T_turb"], p["dt_turb"],
                                        int(p["seed"]), disc)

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


DISC_RINGS = 3          # the rotor-effective field: 3 equal-area rings ...
DISC_SECTORS = 8        # ... of 8 sectors: 24 cells of equal area, one point each
NF_CHUNK = 1024         # pyconturb's frequencies per vectorised chunk (its default 1 loops in Python per frequency)


def disc_points(R: float, rings: int = DISC_RINGS, sectors: int = DISC_SECTORS) -> tuple[np.ndarray, np.ndarray]:
    """(y, z) about the hub of one point per equal-area cell of the disc of radius R: ring k spans radii
    R sqrt(k / rings) .. R sqrt((k + 1) / rings), its points at the radius that halves the ring's area and the
    sectors' middle azimuths, ring k turned by half a sector against ring k - 1."""
    k = np.arange(rings)
    r = R * np.sqrt((k + 0.5) / rings)                  # sqrt of the mean of the ring's bounds squared
    psi = 2.0 * np.pi * (np.arange(sectors)[None, :] + 0.5 + 0.5 * (k[:, None] % 2)) / sectors
    return (r[:, None] * np.sin(psi)).ravel(), (r[:, None] * np.cos(psi)).ravel()


@functools.lru_cache(maxsize=32)
def _pyconturb_series(v_mean: float, sigma: float, z_hub: float, T: float, dt: float, seed: int,
                      disc: tuple[float, float] | None = None) -> np.ndarray:
    """The turbulent part u(t_k) - v_mean at t_k = k dt, k < T/dt, of pyconturb's Kaimal turbulence at the hub
    point, or with ``disc`` = (R, shear) the area average over the disc minus v_mean (cached: the same
    parameters give the same array)."""
    import contextlib
    import io
    import warnings
    with contextlib.redirect_stdout(io.StringIO()), warnings.catch_warnings():
        warnings.simplefilter("ignore")          # pyconturb's pandas deprecation warnings, not the host's business
        import pandas as pd
        from pyconturb import gen_turb
        from pyconturb._utils import _spat_rownames, gen_spat_grid
        from pyconturb.sig_models import constant_sig
        from pyconturb.spectral_models import kaimal_spectrum
        from pyconturb.wind_profiles import constant_profile, power_profile
        if disc is None:
            spat, profile, extra = gen_spat_grid(0.0, float(z_hub), comps=[0]), constant_profile, {}
        else:
            # pyconturb's gen_spat_grid makes rectangular grids only: the disc's points as its spat_df
            y, z = disc_points(float(disc[0]))
            spat = pd.DataFrame(np.vstack([np.zeros_like(y), np.zeros_like(y), y, z + float(z_hub)]),
                                index=_spat_rownames, columns=[f"u_p{i}" for i in range(y.size)])
            profile, extra = power_profile, {"alpha": float(disc[1])}
        nt = int(round(T / dt))
        # pyconturb seeds numpy's GLOBAL generator (np.random.seed): the caller's global state is restored
        saved = np.random.get_state()
        try:
            df = gen_turb(spat, T=float(T), nt=nt, wsp_func=profile, sig_func=constant_sig,
                          spec_func=kaimal_spectrum, seed=int(seed), u_ref=float(v_mean), sig_vals=[float(sigma)],
                          nf_chunk=NF_CHUNK,
                          comps=[0], z_ref=float(z_hub), **extra)
        finally:
            np.random.set_state(saved)
    u = np.ascontiguousarray(df.to_numpy().mean(axis=1), dtype=float) - v_mean
    u.setflags(write=False)
    return u
