"""Comparisons of results that two different compiled paths compute.

The physics is compiled with fast-math flags (hgrbs.numerics.FASTMATH: reassociation, contraction, reciprocal
approximations): LLVM may order the arithmetic of two functions, or of one function inlined in two places,
differently, and the order can change with a numba or LLVM upgrade.  Two such paths agree to the rounding of
their last operations, not bit for bit, so tests that compare them allow ``ULPS`` units in the last place of
each value (``assert_ulps``).  What must stay bit for bit is the SAME path run twice: a restored FMU state
continuing, two instances, a reset; those tests keep ``assert_array_equal``.
"""
import numpy as np

ULPS = 64          # units in the last place of each value (seen: 0 to 2 on numba 0.6x / LLVM 14-15)


def ulps_apart(a, b) -> np.ndarray:
    """How many units in the last place of the larger magnitude each pair of values lies apart."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    scale = np.spacing(np.maximum(np.abs(a), np.abs(b)))
    return np.where(a == b, 0.0, np.abs(a - b) / scale)


def assert_ulps(a, b, ulps: int = ULPS, err_msg: str = "") -> None:
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    assert np.array_equal(np.isfinite(a), np.isfinite(b)), err_msg
    d = ulps_apart(a[np.isfinite(a)], b[np.isfinite(b)])
    worst = float(d.max()) if d.size else 0.0
    assert worst <= ulps, f"{err_msg}: {worst:.3g} ulps apart (allowed {ulps})"
