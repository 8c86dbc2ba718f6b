"""Gear mass element (Eqs. 23, 25): the closed-form solve of one gear's eccentric (x, y, theta) mass block.
Inlined into the kernel's right-hand side."""
from __future__ import annotations

from numba import njit

from .numerics import JIT_INLINE


@njit(**JIT_INLINE)
def gear_block(f, a, ix, ith, im, ij, ea, eb):
    """Solve M a = f for the gear whose x DOF is ix (y, z follow) and theta DOF ith, with
    M = [[m, 0, -m ea], [0, m, m eb], [-m ea, m eb, J + m rho^2]], im = 1/m, ij = 1/J (z decoupled).
    The Schur complement of the theta entry is J + m rho^2 - m rho^2 = J, so theta'' comes first."""
    r1 = f[ix]
    r2 = f[ix + 1]
    tdd = (f[ith] + ea * r1 - eb * r2) * ij
    a[ith] = tdd
    a[ix] = r1 * im + ea * tdd
    a[ix + 1] = r2 * im - eb * tdd
    a[ix + 2] = f[ix + 2] * im
