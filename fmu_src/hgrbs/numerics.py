"""Compilation options shared by every compiled module, and the one elementary function the kernel needs fast.

``sincos`` replaces ``math.cos``/``math.sin`` in the right-hand side: numba has no vector math library here
(no SVML), so each libm call is an opaque ~8 ns call, and one evaluation needs eight angles (the two gears,
the mesh, the torque fluctuation and the four cages): ~85 ns of a ~250 ns evaluation.  Inlined, the eight
polynomial evaluations overlap.  Accuracy is that of fdlibm (< 1 ulp on the reduced argument) up to
|x| = SINCOS_LIMIT, libm beyond (a long run's mesh phase).
"""
from __future__ import annotations

import math

from numba import njit

# fastmath minus nnan/ninf: a state that stops being finite must stay visible to the integrators' check
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}
JIT = dict(cache=True, fastmath=FASTMATH, error_model="numpy", nogil=True)
# element functions are inlined at numba's IR level: left as calls, each bearing's ball loop is a
# latency-bound chain the CPU cannot overlap with the next (one evaluation 360 -> 250 ns)
JIT_INLINE = dict(JIT, inline="always")
# exact IEEE arithmetic: the Cody-Waite reduction below must not be reassociated or contracted.  Not inlined
# by numba (that would hand it the caller's fastmath flags); LLVM inlines it with its own flags kept.
JIT_EXACT = dict(cache=True, error_model="numpy", nogil=True)

# pi/2 split in three (fdlibm __ieee754_rem_pio2): the first two have 33 significant bits, so n * PIO2_1 and
# n * PIO2_2 are exact for |n| < 2**20
INV_PIO2 = 6.36619772367581382433e-01
PIO2_1 = 1.57079632673412561417e+00
PIO2_2 = 6.07710050630396597660e-11
PIO2_3 = 2.02226624879595063154e-21
SINCOS_LIMIT = 1.5e6          # < 2**20 * pi/2: beyond it the reduction would lose bits; libm is used instead
# fdlibm __kernel_sin / __kernel_cos minimax coefficients on |r| <= pi/4
S1, S2, S3, S4, S5, S6 = (-1.66666666666666324348e-01, 8.33333333332248946124e-03, -1.98412698298579493134e-04,
                          2.75573137070700676789e-06, -2.50507602534068634195e-08, 1.58969099521155010221e-10)
C1, C2, C3, C4, C5, C6 = (4.16666666666666019037e-02, -1.38888888888741095749e-03, 2.48015872894767294178e-05,
                          -2.75573143513906633035e-07, 2.08757232129817482790e-09, -1.13596475577881948265e-11)


@njit(**JIT_EXACT)
def sincos(x):
    """(cos x, sin x).  NaN/Inf give NaN (as libm): a diverging state stays visible."""
    if not abs(x) < SINCOS_LIMIT:                  # also NaN
        return math.cos(x), math.sin(x)
    fn = math.floor(x * INV_PIO2 + 0.5)
    r = ((x - fn * PIO2_1) - fn * PIO2_2) - fn * PIO2_3
    z = r * r
    s = r + (z * r) * (S1 + z * (S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)))))
    hz = 0.5 * z
    w = 1.0 - hz
    c = w + (((1.0 - w) - hz) + z * z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6))))))
    q = int(fn) & 3                                # quadrant: selects, not branches (no mispredictions)
    odd = (q & 1) != 0
    ss = c if odd else s
    cs = s if odd else c
    return (-cs if ((q + 1) & 2) != 0 else cs), (-ss if (q & 2) != 0 else ss)
