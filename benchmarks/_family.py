"""The seeded family of random stabilisable plants used by the scaling benchmark."""

from __future__ import annotations

import numpy as np

from adaptive_hinf import Ellipsoid, PerformanceWeights, UncertainAffineSystem


def random_plant(seed: int, n: int, n_par: int, scale: float = 0.3
                 ) -> tuple[UncertainAffineSystem, Ellipsoid]:
    """Companion-form plant (stabilisable by construction), uncertainty in the last row of
    A and in the input gain, so every coordinate matters and nothing can be pruned."""
    rng = np.random.default_rng(seed)
    A0 = np.diag(np.ones(n - 1), 1)
    A0[-1] = rng.uniform(-3, 1, n)
    B0 = np.zeros((n, 1))
    B0[-1] = rng.uniform(1, 5)
    A = np.zeros((n_par, n, n))
    A[:, -1] = scale * rng.standard_normal((n_par, n)) / np.sqrt(n_par)
    B = np.zeros((n_par, n, 1))
    B[:, -1] = scale * B0[-1] * rng.uniform(-1, 1, (n_par, 1)) / np.sqrt(n_par)
    Bw0 = np.zeros((n, 1))
    Bw0[-1] = 1.0
    plant = UncertainAffineSystem(A0=A0, A=A, B0=B0, B=B, Bw0=Bw0, C1=np.eye(1, n))
    return plant, Ellipsoid(np.full(n_par, 0.5))


def weights_for(nbar: int, m: int) -> PerformanceWeights:
    """``z = [x̄; u]``."""
    return PerformanceWeights(np.vstack([np.eye(nbar), np.zeros((m, nbar))]),
                              np.vstack([np.zeros((nbar, m)), np.eye(m)]))


def family_sizes() -> list[tuple[int, int]]:
    """``(N, n)`` for N = 1..8, n = min(N + 1, 6)."""
    return [(N, min(N + 1, 6)) for N in range(1, 9)]
