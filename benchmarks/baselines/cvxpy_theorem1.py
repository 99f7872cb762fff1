"""Baseline: Theorem 1 written in cvxpy as a user would, one ``bmat`` per corner pair, all
``4^N`` pairs, and a certificate looped pair by pair."""

from __future__ import annotations

import itertools
import time
from typing import Any

import cvxpy as cp
import numpy as np

from adaptive_hinf.models import AugmentedSystem, Ellipsoid, PerformanceWeights
from adaptive_hinf.synthesis import hinf_norm
from adaptive_hinf.synthesis._cvxpy_backend import CLARABEL_DEFAULTS


def _delta_min(A: np.ndarray, Bw: np.ndarray, C: np.ndarray, Gamma: np.ndarray,
               X: np.ndarray) -> float:
    """Smallest δ for which the X-form bounded-real LMI holds (two Schur complements)."""
    Z = C @ X
    L = A @ X + X @ A.T + Z.T @ Z
    if np.linalg.eigvalsh(0.5 * (L + L.T))[-1] >= 0:
        return float("inf")
    W = Bw + Z.T @ Gamma
    S = Gamma.T @ Gamma + W.T @ np.linalg.solve(-L, W)
    return float(np.linalg.eigvalsh(0.5 * (S + S.T))[-1])


def _full_lmi(A: np.ndarray, Bw: np.ndarray, C: np.ndarray, Gamma: np.ndarray,
              X: np.ndarray, delta: float) -> np.ndarray:
    """LMI (16) assembled numerically."""
    M, Z = A @ X, C @ X
    F = np.block([[M + M.T, Bw, Z.T], [Bw.T, -delta * np.eye(Bw.shape[1]), Gamma.T],
                  [Z, Gamma, -np.eye(Z.shape[0])]])
    return 0.5 * (F + F.T)


def theorem1_cvxpy(aug: AugmentedSystem, ellipsoid: Ellipsoid, weights: PerformanceWeights,
                   K0: np.ndarray, *, solver: str = "CLARABEL", eps: float = 1e-9,
                   solver_options: dict[str, Any] | None = None) -> dict[str, Any]:
    """Minimise δ over X, Y_1..Y_N s.t. LMI (16) at every corner pair; K_i = Y_i X⁻¹."""
    t0 = time.perf_counter()
    w = weights.checked_for(aug)
    nbar, m, big_n = aug.n_states, aug.n_inputs, aug.n_params
    corners = ellipsoid.bounding_box().vertices()
    X = cp.Variable((nbar, nbar), symmetric=True)
    Y = [cp.Variable((m, nbar)) for _ in range(big_n)]
    d = cp.Variable()
    la, q = aug.n_exogenous, w.n_outputs
    cons = [X >> eps * np.eye(nbar)]
    for th, thh in itertools.product(corners, corners):
        Ah, Bh, _ = aug.at(thh)
        _, Bt, Bwt = aug.at(th)
        dY = sum(thh[i] * Y[i] for i in range(big_n))
        M = (Ah + Bh @ K0) @ X + Bt @ dY
        Z = (w.C + w.D @ K0) @ X + w.D @ dY
        F = cp.bmat([[M + M.T, Bwt, Z.T], [Bwt.T, -d * np.eye(la), w.Gamma.T],
                     [Z, w.Gamma, -np.eye(q)]])
        cons.append((F + F.T) / 2 << -eps * np.eye(nbar + la + q))
    prob = cp.Problem(cp.Minimize(d), cons)
    opts = dict(CLARABEL_DEFAULTS) if solver == "CLARABEL" else {}
    opts.update(solver_options or {})
    prob.solve(solver=solver, **opts)
    Xv = 0.5 * (X.value + X.value.T)
    K = np.stack([np.linalg.solve(Xv.T, Y[i].value.T).T for i in range(big_n)])
    return {"X": Xv, "K": K, "gamma": float(np.sqrt(d.value)), "status": prob.status,
            "solve_time": float(prob.solver_stats.solve_time),
            "iterations": prob.solver_stats.num_iters, "n_lmis": len(cons) - 1,
            "time": time.perf_counter() - t0}


def certificate_loop(aug: AugmentedSystem, ellipsoid: Ellipsoid, weights: PerformanceWeights,
                     K0: np.ndarray, K: np.ndarray, X: np.ndarray, rtol: float = 1e-6
                     ) -> dict[str, Any]:
    """The certificate pair by pair: δ_min, LMI eigenvalues, frozen H∞ norms, poles."""
    w = weights.checked_for(aug)
    corners = ellipsoid.bounding_box().vertices()
    deltas, lmis, frozen = [], [], []
    mats = []
    for th, thh in itertools.product(corners, corners):
        Ah, Bh, _ = aug.at(thh)
        _, Bt, Bwt = aug.at(th)
        dK = np.tensordot(thh, K, axes=1)
        A_M = Ah + Bh @ K0 + Bt @ dK
        C_cl = w.C + w.D @ (K0 + dK)
        mats.append((A_M, Bwt, C_cl))
        deltas.append(_delta_min(A_M, Bwt, C_cl, w.Gamma, X))
    g = float(np.sqrt(max(deltas)))
    for A_M, Bwt, C_cl in mats:
        lmis.append(np.linalg.eigvalsh(_full_lmi(A_M, Bwt, C_cl, w.Gamma, X,
                                                 (g * (1 + rtol)) ** 2))[-1])
        frozen.append(hinf_norm(A_M, Bwt, C_cl, w.Gamma))
        np.linalg.eigvals(A_M)
    return {"gamma": g, "passed": bool(max(lmis) < 0 and max(frozen) <= g * (1 + rtol))}
