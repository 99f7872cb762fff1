r"""Theorem 1 with ``2^N`` LMIs instead of ``4^N``: the true parameter ``θ`` handled by a
scaled bound (a D-scaling / S-procedure relaxation), only the estimate ``θ̂`` by vertices.

For a fixed ``θ̂`` LMI (16) is affine in ``θ``,

.. math:: F(θ, θ̂) = Φ(θ̂) + \sum_j θ_j (L_j R_j + R_j^T L_j^T),

with ``L_j = E_1 [B̄_j, B̄_ωj]`` (constant) and ``R_j = [[Δ, 0, 0], [0, I, 0]]`` (affine in
the decision variables, ``Δ = Σ_i θ̂_i Y_i``). For any ``S_j ≻ 0`` and ``|θ_j| <= h_j``,
``θ_j (L_jR_j + R_jᵀL_jᵀ) ≼ L_j S_j L_jᵀ + h_j² R_jᵀ S_j⁻¹ R_j``, so

.. math::

    \begin{bmatrix} Φ(θ̂) + \sum_j L_j S_j L_j^T & h_1 R_1^T & \cdots \\
    h_1 R_1 & -S_1 & \\ \vdots & & \ddots \end{bmatrix} \prec 0

at the ``2^N`` corners ``θ̂`` implies LMI (16) at all ``4^N`` corner pairs. It is
sufficient, not necessary: the level it certifies is an upper bound on the vertex
method's (the benchmark reports by how much). The returned design is checked by the same
certificate as every other, at all ``4^N`` pairs.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from .._validation import FloatArray
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights
from ._cvxpy_backend import CvxpyLMIProblem
from .certificate import relevant_coordinates

__all__ = ["scaled_relaxation_problem"]


def _theta_blocks(aug: AugmentedSystem, j: int, dY: cp.Expression, s: int
                  ) -> tuple[FloatArray, cp.Expression] | None:
    """``(L_j, R_j)`` of coordinate ``j`` (module docstring), or None if ``θ_j`` is absent."""
    nbar, m, la = aug.n_states, aug.n_inputs, aug.n_exogenous
    cols_b = [c for c in range(m) if np.any(aug.B[j][:, c] != 0)]
    cols_w = [c for c in range(la) if np.any(aug.Bw[j][:, c] != 0)]
    if not cols_b and not cols_w:
        return None
    E1 = np.vstack([np.eye(nbar), np.zeros((s - nbar, nbar))])
    Lj = E1 @ np.hstack([aug.B[j][:, cols_b], aug.Bw[j][:, cols_w]])
    rows: list[cp.Expression] = [cp.hstack([dY[c, :], np.zeros(s - nbar)]) for c in cols_b]
    for c in cols_w:  # row c of [0, I, 0]
        e = np.zeros(s)
        e[nbar + c] = 1.0
        rows.append(cp.Constant(e))
    return Lj, cp.vstack(rows)


def scaled_relaxation_problem(
    aug: AugmentedSystem, ellipsoid: Ellipsoid, w: PerformanceWeights,
    K0: FloatArray | None, *, strictness: float,
) -> CvxpyLMIProblem:
    """``min δ`` s.t. the relaxed LMIs at the ``2^k`` corners ``θ̂`` (module docstring).

    Parameters
    ----------
    aug, ellipsoid, w
    K0 : ndarray, shape (m, n̄), or None
        None co-designs ``K0`` (``Y0 = K0 X``; ``K0`` enters through ``B̄(θ̂)`` only, so
        the relaxation in ``θ`` is unchanged).
    strictness : float

    Returns
    -------
    CvxpyLMIProblem
        Variables ``X``, ``delta``, ``Y1..YN`` (and ``Y0``), plus the scalings.
    """
    nbar, m, n_par = aug.n_states, aug.n_inputs, aug.n_params
    la, q = aug.n_exogenous, w.n_outputs
    s = nbar + la + q
    t_coords, h_coords = relevant_coordinates(aug, True)
    box = ellipsoid.bounding_box()
    hw = box.half_widths
    X = cp.Variable((nbar, nbar), symmetric=True, name="X")
    Y = [cp.Variable((m, nbar), name=f"Y{i + 1}") for i in range(n_par)]
    delta = cp.Variable(name="delta")
    variables: dict[str, cp.Expression] = {"X": X, "delta": delta}
    Y0 = None
    if K0 is None:
        Y0 = cp.Variable((m, nbar), name="Y0")
        variables["Y0"] = Y0
    variables.update({f"Y{i + 1}": Y[i] for i in range(n_par)})
    cons: list[cp.Constraint] = [X >> strictness * np.eye(nbar)]
    lmis: list[cp.Expression] = []
    size = s
    for thh in box.vertices(h_coords):
        Ah, Bh, _ = aug.at(thh)
        dY = sum((thh[i] * Y[i] for i in range(n_par) if thh[i] != 0),
                 start=cp.Constant(np.zeros((m, nbar))))
        k0x = K0 @ X if Y0 is None else Y0
        M = Ah @ X + Bh @ k0x + aug.B0 @ dY
        Z = w.C @ X + w.D @ k0x + w.D @ dY
        Phi = cp.bmat([[M + M.T, aug.Bw0, Z.T], [aug.Bw0.T, -delta * np.eye(la), w.Gamma.T],
                       [Z, w.Gamma, -np.eye(q)]])
        blocks = [(hw[j], *b) for j in t_coords
                  if (b := _theta_blocks(aug, j, dY, s)) is not None]
        if not blocks:
            F = Phi
        else:
            rs = [lj.shape[1] for _, lj, _ in blocks]
            scalings = [cp.Variable((r, r), symmetric=True) for r in rs]
            top = [Phi + sum(lj @ sj @ lj.T for (_, lj, _), sj in zip(blocks, scalings,
                                                                    strict=True))]
            top += [h * rj.T for h, _, rj in blocks]
            rows_f = [top]
            for i, (h, _, rj) in enumerate(blocks):
                rows_f.append([h * rj] + [(-scalings[i] if k == i else np.zeros((rs[i], rs[k])))
                                          for k in range(len(blocks))])
            F = cp.bmat(rows_f)
        size = int(F.shape[0])
        F = (F + F.T) / 2
        lmis.append(F)
        cons.append(F << -strictness * np.eye(size))
    return CvxpyLMIProblem(problem=cp.Problem(cp.Minimize(delta), cons), lmis=lmis,
                           variables=variables, lmi_size=size)
