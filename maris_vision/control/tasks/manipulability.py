"""Manipulability: the arm's Yoshikawa measure stays above a minimum (inequality).

μ = sqrt(det(J Jᵀ)) of the end-effector's 6x7 arm Jacobian. It depends on the arm joints only (a
rotation of the world leaves it unchanged), and its gradient is analytic. For revolute joints with
world axes z_i and linear columns l_i, ∂J_j/∂q_i = [z_i × l_j; z_i × z_j] for i <= j and
[z_j × l_i; 0] for i > j; with B = (J Jᵀ)⁻¹ J, ∂μ/∂q_i = μ Σ_j B_j · ∂J_j/∂q_i, which the triple
product turns into prefix and suffix sums: ∂μ/∂q_i = μ (z_i · Σ_{j>=i} C_j + l_i · Σ_{j<i} D_j) with
C_j = l_j × B_lin,j + z_j × B_ang,j and D_j = B_lin,j × z_j.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.linalg import cross
from maris_vision.control.objective import InequalityObjective, ObjectiveTerms
from maris_vision.control.state import ControlState
from maris_vision.control.system import ARM, Y_DIM

_FRAME = "ee"


def manipulability_and_gradient(J_arm: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
    """μ and ∂μ/∂q_arm from the 6x7 world-aligned arm Jacobian (revolute joints)."""
    M = J_arm @ J_arm.T
    mu = math.sqrt(max(float(np.linalg.det(M)), 0.0))
    B = np.linalg.solve(M, J_arm)
    L, Z, BL, BA = J_arm[:3].T, J_arm[3:].T, B[:3].T, B[3:].T  # (7, 3) each
    C = cross(L, BL) + cross(Z, BA)
    D = cross(BL, Z)
    suffix = np.cumsum(C[::-1], axis=0)[::-1]  # Σ_{j>=i} C_j
    prefix = np.cumsum(D, axis=0) - D  # Σ_{j<i} D_j
    return mu, mu * ((Z * suffix).sum(axis=1) + (L * prefix).sum(axis=1))


class Manipulability(InequalityObjective):
    """μ(q_arm) >= min_value."""

    dim = 1

    def __init__(self, min_value: float = 0.05, band: float = 0.05, gain: float = 1.0, max_rate: float = 0.05) -> None:
        super().__init__("manipulability", min_value, np.inf, band, gain, max_rate)

    def compute(self, state: ControlState) -> ObjectiveTerms:
        """x = μ; J = ∂μ/∂q_arm on the arm columns (vehicle motion does not change μ)."""
        mu, grad = manipulability_and_gradient(state.configuration.jacobian(_FRAME)[:, ARM])
        J = np.zeros((1, Y_DIM))
        J[0, ARM] = grad
        return self.terms(np.array([mu]), J)
