"""Small numerical helpers shared by the model generator and the calibrations (no ROS)."""

from typing import Callable

import numpy as np


def solve_newton(residual: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
                 tol: float = 1e-12, iterations: int = 50, step: float = 1e-7) -> np.ndarray:
    """Newton's method on a square system with a forward-difference Jacobian.

    Returns the last iterate; the caller checks the residual it needs.
    """
    x = np.array(x0, dtype=float)
    for _ in range(iterations):
        r = residual(x)
        if np.max(np.abs(r)) < tol:
            break
        jac = np.empty((r.size, x.size))
        for k in range(x.size):
            dx = np.zeros(x.size)
            dx[k] = step
            jac[:, k] = (residual(x + dx) - r) / step
        x = x - np.linalg.solve(jac, r)
    return x
