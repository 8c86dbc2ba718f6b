"""The static solve's energy minimisation, compiled (GearStage.static_equilibrium).

The static state minimises the total potential energy (kernel.static_energy: springs, mesh, Hertz contacts,
weights, end torques), which is convex here.  At rest every bearing is out of contact and the structure
floats, so the force residual has no gradient along that translation and Newton's matrix is singular: a
Levenberg-damped Newton step on the energy, (H + lambda I) p = -g, accepted when the energy falls (lambda
shrinks) and retried with a larger lambda when it does not, walks into contact and then converges like
Newton.  scipy's trust-exact did the same from Python in ~5 ms per FMU start (energy from the numpy
reference, its subproblem's eigen-solves); this runs in well under 1 ms.  Written by hand because scipy's
minimisers call back into Python at every evaluation.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .dofs import N_STATE
from .kernel import KINEMATIC, force_jacobian_fd, generalized_forces, static_energy
from .numerics import JIT

LAMBDA_START = 1e-3        # initial damping, relative to the largest diagonal entry of the scaled Hessian
LAMBDA_DOWN = 1.0 / 3.0    # after an accepted step
LAMBDA_UP = 10.0           # after a rejected one
LAMBDA_MAX = 1e12          # relative: beyond it the step is nil, the minimisation gives up


@njit(**JIT)
def _state(x, free, scale):
    y = np.zeros(N_STATE)
    for i in range(free.shape[0]):
        y[free[i]] = x[i] * scale[i]
    return y


@njit(**JIT)
def minimise_static_energy(x0, free, scale, fscale, t, P, U, steps, gtol, maxiter):
    """Minimise static_energy(state(x)) / fscale over the scaled free coordinates x (y[free] = x scale) from
    x0 until the largest gradient entry is below gtol.  Returns (x, iterations, converged)."""
    n = free.shape[0]
    x = x0.copy()
    E = static_energy(t, _state(x, free, scale), P, U) / fscale
    lam = -1.0
    H = np.empty((n, n))
    grad = np.empty(n)
    for it in range(maxiter):
        y = _state(x, free, scale)
        f = generalized_forces(t, y, P, U)
        gmax = 0.0
        for i in range(n):
            grad[i] = -f[free[i]] / fscale * scale[i]
            gmax = max(gmax, abs(grad[i]))
        if gmax < gtol:
            return x, it, True
        K = force_jacobian_fd(y, P, U, KINEMATIC, steps, 0)
        dmax = 0.0
        for i in range(n):
            for j in range(n):
                H[i, j] = 0.5 * (K[free[i], free[j]] + K[free[j], free[i]]) * scale[i] * scale[j] / fscale
            dmax = max(dmax, abs(H[i, i]))
        dmax = dmax if dmax > 0.0 else 1.0
        if lam < 0.0:
            lam = LAMBDA_START * dmax
        accepted = False
        while lam <= LAMBDA_MAX * dmax:
            A = H.copy()
            for i in range(n):
                A[i, i] += lam
            p = np.linalg.solve(A, -grad)
            xn = x + p
            En = static_energy(t, _state(xn, free, scale), P, U) / fscale
            if math.isfinite(En) and En < E:
                x = xn
                E = En
                lam *= LAMBDA_DOWN
                accepted = True
                break
            lam *= LAMBDA_UP
        if not accepted:
            return x, it, False
    return x, maxiter, False
