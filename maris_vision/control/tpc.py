"""The unified task-priority algorithm (Simetti & Casalino) that turns prioritised objectives into ẏ.

Levels k = 1..N, each with stacked Jacobian J_k, reference rates ẋ̄_k and activations A_k = diag(a_k):

    ρ₀ = 0, Q₀ = I
    X_k = J_k Q_{k−1}
    ρ_k = ρ_{k−1} + Q_{k−1} X_k^{#A_k,Q_{k−1}} (ẋ̄_k − J_k ρ_{k−1})
    Q_k = Q_{k−1} (I − X_k^{#A_k,Q_{k−1}} X_k)     (the paper: X_k^{#A_k,I}; see below)

with the activation- and task-regularised pseudo-inverse of E. Simetti and G. Casalino, "A novel
practical technique to integrate inequality control objectives and task transitions in priority
based control", J. Intell. Robot. Syst. 84 (2016) 877–902:

    X^{#A,Q} = (Xᵀ A X + η (I − Q)ᵀ(I − Q) + Vᵀ P V)^# Xᵀ A A,

V the eigenvectors of the bracketed symmetric matrix and P a bell-shaped regularisation of its small
eigenvalues (P = p(s) with p(0) = `reg_max`, p(s) = 0 for s >= `reg_threshold`, C1 in between).

This is issue 6's form written with G_k = A_k J_k, σ̇_k = A_k ẋ̄_k, Ḡ_k = G_k Q_{k−1} and
Ḡ_k^# := (Xᵀ A X + η(I−Q)ᵀ(I−Q) + VᵀPV)^# Xᵀ A, so that Ḡ^# σ̇ = X^{#A,Q} ẋ̄ and Ḡ^# G = X^{#A,Q} J,
and ρ_k = (I − Q_{k−1} Ḡ_k^# G_k) ρ_{k−1} + Q_{k−1} Ḡ_k^# σ̇_k, Q_k = Q_{k−1}(I − Ḡ_k^# Ḡ_k): by default
the same inverse serves ρ and Q, as the issue writes it (one eigendecomposition per level);
`TPCSettings.paper_projector` uses X^{#A,I} in the projector as the paper does. A row whose activation goes
to 0 contributes in proportion to a² over a bounded denominator, so ẏ is continuous while
activations pass their transition zones; with A = I, η = 0 and P = 0 it is the exact nested
(lexicographic) least-squares solution. Remaining freedom (Q_N ≠ 0) is left unused: ẏ has the least
norm compatible with the levels, and the stack's last level (vehicle motion minimality) spends it.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from maris_vision.control.linalg import clip, sym_eig
from maris_vision.control.system import Y_DIM


@dataclass
class Level:
    """One priority level, objectives stacked: J (m x Y_DIM), reference rates (m), activations (m)."""

    J: NDArray[np.float64]
    xdot_ref: NDArray[np.float64]
    activation: NDArray[np.float64]


@dataclass(frozen=True)
class TPCSettings:
    """Regularisation of the pseudo-inverse; `exact()` turns it off (lexicographic least squares)."""

    eta: float = 0.05  # task (Q) regularisation weight
    reg_threshold: float = 3e-2  # eigenvalues of XᵀAX (≈ σ²) below this are regularised
    reg_max: float = 3e-2  # regularisation at eigenvalue 0 (damping² of a damped least squares)
    rank_tol: float = 1e-10  # relative eigenvalue cut-off when no regularisation applies
    # False: one inverse per level for ρ and Q, as issue 6 writes the algorithm. True: the projector uses
    # X^{#A,I} as in Simetti & Casalino's paper (a second eigendecomposition per level). Both keep ẏ
    # continuous and coincide when Q is a projector and activations are 0 or 1.
    paper_projector: bool = False

    @classmethod
    def exact(cls) -> TPCSettings:
        """No regularisation: X^{#A,Q} becomes the Moore–Penrose pseudo-inverse for A = I."""
        return cls(eta=0.0, reg_threshold=0.0, reg_max=0.0)


_I = np.eye(Y_DIM)


def regularised_pinv(
    X: NDArray[np.float64], a: NDArray[np.float64], Q: NDArray[np.float64] | None, settings: TPCSettings, scale: float = 1.0
) -> NDArray[np.float64]:
    """X^{#A,Q} (Y_DIM x m) of Simetti & Casalino; Q = None means Q = I (no task regularisation).

    `scale` (the squared size of the unprojected rows) sets the rank cut-off when regularisation is
    off: once Q has used up the freedom, X = J Q is round-off, which must not be inverted.
    """
    a_rows = a[:, None]
    AX = X * a_rows
    M = X.T @ AX
    if Q is not None and settings.eta > 0.0:
        IQ = _I - Q
        M += settings.eta * (IQ.T @ IQ)
    s, U = sym_eig(M)
    if settings.reg_threshold > 0.0:
        # s + p(s), p(s) = reg_max (1 − ramp(s / threshold)): a C1 bell that vanishes beyond the threshold
        u = clip(s * (1.0 / settings.reg_threshold), 0.0, 1.0)
        inv = 1.0 / (np.maximum(s, 0.0) + (0.5 * settings.reg_max) * (1.0 + np.cos(np.pi * u)))
    else:
        cutoff = settings.rank_tol * max(scale, 1e-300)
        inv = np.where(s > cutoff, 1.0 / np.where(s > cutoff, s, 1.0), 0.0)
    return (U * inv) @ (U.T @ (AX * a_rows).T)


class TPCSolver:
    """Solves the prioritised levels for ẏ (unclipped: see `scale_to_limits`)."""

    def __init__(self, settings: TPCSettings | None = None) -> None:
        self.settings = settings or TPCSettings()

    def solve(self, levels: Sequence[Level]) -> NDArray[np.float64]:
        """ẏ from the levels, highest priority first."""
        cfg = self.settings
        exact = cfg.reg_threshold <= 0.0
        rho = np.zeros(Y_DIM)
        Q: NDArray[np.float64] | None = None  # None stands for I until a level is active (saves products)
        for level in levels:
            a = level.activation
            if not a.any():
                continue  # a fully inactive level changes neither ρ nor Q: skipping it is exact
            J = level.J
            X = J if Q is None else J @ Q
            scale = float(a @ (J * J).sum(axis=1)) if exact else 1.0
            W = regularised_pinv(X, a, Q, cfg, scale)
            residual = level.xdot_ref - J @ rho
            rho = rho + (W @ residual if Q is None else Q @ (W @ residual))
            if cfg.paper_projector and Q is not None:
                W = regularised_pinv(X, a, None, cfg, scale)
            Q = _I - W @ X if Q is None else Q - Q @ (W @ X)
        return rho


def scale_to_limits(ydot: NDArray[np.float64], limits: NDArray[np.float64]) -> NDArray[np.float64]:
    """ẏ scaled down uniformly so every component is within its limit (keeps direction and priorities)."""
    ratio = float((np.abs(ydot) / limits).max())
    return ydot / ratio if ratio > 1.0 else ydot
