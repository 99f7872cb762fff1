r"""Conic data of X-form bounded-real LMIs built in NumPy and solved by Clarabel directly.

cvxpy spends most of a Theorem 1 design building and canonicalising expressions; the
solver itself takes a fraction of that. This module writes Clarabel's standard form

.. math:: \min_x\ q^T x \quad \text{s.t.}\quad b - A x \in \mathcal{K}

directly, with one positive semidefinite cone per LMI, as a ``scipy.sparse`` matrix
assembled by vectorised index arithmetic.

Conventions
-----------
Clarabel's ``PSDTriangleConeT(n)`` holds ``svec(S)``: the upper triangle of ``S`` read
column by column, ``(0,0), (0,1), (1,1), (0,2), (1,2), (2,2), …``, with the off-diagonal
entries multiplied by ``√2`` (so that ``svec(S)ᵀsvec(T) = tr(ST)``). Entry ``(i, j)``,
``i <= j``, sits at position ``j(j+1)/2 + i``. The tests check the whole build against
cvxpy's answer to the same problem.

The family of LMIs
------------------
Every LMI handled here has the shape of LMI (16) (and of the nominal bounded-real LMI, its
special case):

.. math::

    F_p = \begin{bmatrix} \mathrm{He}(A_p X + Σ_v B_{p,v} Y_v) & W_p &
          (C_p X + Σ_v D_{p,v} Y_v)^T \\
          W_p^T & -δ I & Γ^T \\ C_p X + Σ_v D_{p,v} Y_v & Γ & -I \end{bmatrix} \prec 0,

in the variables ``X = Xᵀ`` (``n̄ × n̄``), ``Y_1..Y_V`` (``m × n̄``) and ``δ = γ²``.
For Theorem 1 the ``Y_v`` are ``Y_i = K_i X`` with ``B_{p,i} = θ̂_{p,i} B̄(θ_p)``,
``D_{p,i} = θ̂_{p,i} D``, and, when ``K0`` is co-designed, ``Y_0 = K0 X`` with
``B_{p,0} = B̄(θ̂_p)``, ``D_{p,0} = D``. The variable vector is
``x = [upper triangle of X (column-major); vec_r(Y_1); …; vec_r(Y_V); δ]`` with ``vec_r``
row-major.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

import clarabel
import numpy as np
import scipy.sparse as sp

from .._validation import FloatArray
from ._method_base import MU_CAP, GainCondition

__all__ = [
    "ConicSolution",
    "LMIFamily",
    "build_affine_family",
    "build_lmi_family",
    "solve_conic",
    "svec",
    "svec_index",
    "unit_symmetric",
    "with_gain_condition",
]

_SQRT2 = float(np.sqrt(2.0))

#: Tolerances used by default: the certificate is checked afterwards, so accuracy matters
#: (the same values as the cvxpy backend, ``_cvxpy_backend.CLARABEL_DEFAULTS``).
DEFAULT_SETTINGS: dict[str, Any] = {
    "tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9, "tol_feas": 1e-9, "max_iter": 500,
}


@lru_cache(maxsize=64)
def svec_index(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Position of every matrix entry in ``svec`` and its scale.

    Returns
    -------
    pos : ndarray of int, shape (n, n)
        ``pos[i, j]`` is the svec position of entry ``(min(i,j), max(i,j))``.
    scale : ndarray, shape (n, n)
        ``√2`` off the diagonal, 1 on it.
    """
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    lo, hi = np.minimum(i, j), np.maximum(i, j)
    pos = hi * (hi + 1) // 2 + lo
    scale = np.where(i == j, 1.0, _SQRT2)
    pos.setflags(write=False)
    scale.setflags(write=False)
    return pos, scale


def svec(S: FloatArray) -> FloatArray:
    """``svec`` of a symmetric matrix (or of a stack ``(..., n, n)``) in Clarabel's order."""
    n = S.shape[-1]
    iu, ju = np.triu_indices(n)
    order = np.lexsort((iu, ju))  # column-major upper triangle
    rows, cols = iu[order], ju[order]
    scale = np.where(rows == cols, 1.0, _SQRT2)
    return np.asarray(S[..., rows, cols] * scale, dtype=np.float64)


@dataclass(frozen=True, eq=False)
class LMIFamily:
    """Clarabel data ``(q, A, b, cones)`` of a family of LMI (16)-shaped constraints.

    Attributes
    ----------
    A : scipy.sparse.csc_matrix, shape (n_rows, n_var)
    b : ndarray, shape (n_rows,)
    q : ndarray, shape (n_var,)
        Objective; ``e_δ`` (minimise ``δ``) by default.
    cones : list
        Clarabel cone objects, in row order.
    n_states, n_inputs, n_params : int
        ``n̄``, ``m`` and the number of ``Y`` variables.
    n_lmis : int
    lmi_size : int
    """

    A: sp.csc_matrix
    b: FloatArray
    q: FloatArray
    cones: list[Any]
    n_states: int
    n_inputs: int
    n_params: int
    n_lmis: int
    lmi_size: int

    @property
    def n_var(self) -> int:
        """Length of the variable vector."""
        return int(self.A.shape[1])

    def unpack(self, x: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """``(X, Y, δ)`` from a solution vector; ``Y`` has shape ``(n_params, m, n̄)``."""
        nbar, m, big_n = self.n_states, self.n_inputs, self.n_params
        nx = nbar * (nbar + 1) // 2
        pos, _ = svec_index(nbar)
        X = np.asarray(x[:nx][pos], dtype=np.float64)
        ny = big_n * m * nbar
        Y = np.asarray(x[nx:nx + ny], dtype=np.float64).reshape(big_n, m, nbar)
        return X, Y, float(x[nx + ny])


def _x_terms(nbar: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For every ``X`` variable (upper entry ``(a, b)``): the source column ``a`` and the
    target column ``b`` of its two terms ``M = A E``, plus the variable index."""
    a_list, c_list, var = [], [], []
    k = 0
    for bb in range(nbar):
        for aa in range(bb + 1):
            # X = E_ab + E_ba (or E_aa): A X has column b equal to A[:, a] and column a
            # equal to A[:, b].
            a_list.append(aa)
            c_list.append(bb)
            var.append(k)
            if aa != bb:
                a_list.append(bb)
                c_list.append(aa)
                var.append(k)
            k += 1
    return np.array(a_list), np.array(c_list), np.array(var)


def build_lmi_family(
    A_p: FloatArray, W_p: FloatArray, C_p: FloatArray, Gamma: FloatArray, B_v: FloatArray,
    D_v: FloatArray, *, strictness: float, delta: float | None = None,
) -> LMIFamily:
    r"""Assemble the constraints ``F_p ≼ -strictness·I`` and ``X ≽ strictness·I``.

    Parameters
    ----------
    A_p : ndarray, shape (P, n̄, n̄)
    W_p : ndarray, shape (P, n̄, l_a)
    C_p : ndarray, shape (P, q, n̄)
    Gamma : ndarray, shape (q, l_a)
    B_v : ndarray, shape (P, V, n̄, m)
        ``B_{p,v}``, the coefficient of ``Y_v`` in the first block.
    D_v : ndarray, shape (P, V, q, m)
        ``D_{p,v}``, its coefficient in the last block row.
    strictness : float
    delta : float, optional
        A fixed level ``δ = γ²``: the variable ``δ`` is then pinned by an equality.

    Returns
    -------
    LMIFamily
        With ``q = e_δ``.

    Notes
    -----
    Each variable changes one or two columns of the first block column of ``F_p``: for
    ``X_ab`` the term ``A_p E`` puts ``A_p[:, a]`` in column ``b`` (and ``A_p[:, b]`` in
    column ``a``), likewise ``C_p E`` in the last block row; for ``Y_v[r, c]`` the term
    ``B_{p,v} e_r e_cᵀ`` puts ``B_{p,v}[:, r]`` in column ``c``. A term ``w e_cᵀ``
    contributes ``w e_cᵀ + e_c wᵀ`` to ``F_p``, whose svec entries are ``√2 w_i`` at
    ``(i, c)``, ``i ≠ c``, and ``2 w_c`` at ``(c, c)``.
    """
    n_lmi, big_n, nbar, m = B_v.shape
    la = W_p.shape[2]
    q = C_p.shape[1]
    s = nbar + la + q
    tri = s * (s + 1) // 2
    nx = nbar * (nbar + 1) // 2
    ny = big_n * m * nbar
    n_var = nx + ny + 1
    pos, _ = svec_index(s)
    # contribution scale of a term w e_cᵀ: √2 off the diagonal, 2 on it
    term_scale = np.where(np.eye(s, dtype=bool), 2.0, _SQRT2)

    # ---- the column vectors w = [A col; 0; C col] of the X terms, shape (P, s, nbar)
    Wx = np.zeros((n_lmi, s, nbar))
    Wx[:, :nbar] = A_p
    Wx[:, nbar + la:] = C_p
    src, tgt, xvar = _x_terms(nbar)
    # values (P, terms, s) at svec rows pos[i, tgt]
    vx = Wx[:, :, src].transpose(0, 2, 1) * term_scale[:, tgt].T[None]
    rx = np.broadcast_to(pos[:, tgt].T[None], vx.shape)
    cx = np.broadcast_to(xvar[None, :, None], vx.shape)

    # ---- Y terms: w = [B_{p,v} col r; 0; D_{p,v} col r] in column c
    Wb = np.zeros((n_lmi, big_n, s, m))
    Wb[:, :, :nbar] = B_v
    Wb[:, :, nbar + la:] = D_v
    # (P, V, m, nbar(c), s)
    vy = (Wb.transpose(0, 1, 3, 2)[:, :, :, None, :]
          * term_scale.T[None, None, None, :nbar, :])
    ry = np.broadcast_to(pos[:, :nbar].T[None, None, None], vy.shape)
    yvar = nx + np.arange(ny).reshape(big_n, m, nbar)
    cy = np.broadcast_to(yvar[None, :, :, :, None], vy.shape)

    # ---- δ: -I in the second diagonal block
    dd = nbar + np.arange(la)
    rd = np.broadcast_to(pos[dd, dd][None], (n_lmi, la))
    vd = np.full((n_lmi, la), -1.0)
    cd = np.full((n_lmi, la), n_var - 1)

    offset = (np.arange(n_lmi) * tri)
    rows = np.concatenate([
        (rx + offset[:, None, None]).ravel(), (ry + offset[:, None, None, None, None]).ravel(),
        (rd + offset[:, None]).ravel()])
    cols = np.concatenate([cx.ravel(), cy.ravel(), cd.ravel()])
    vals = np.concatenate([vx.ravel(), vy.ravel(), vd.ravel()])
    keep = vals != 0.0
    rows_lmi = n_lmi * tri

    # ---- constant part: b = svec(-F0 - εI); F0 has W_p, Γᵀ and -I
    F0 = np.zeros((n_lmi, s, s))
    F0[:, :nbar, nbar:nbar + la] = W_p
    F0[:, nbar:nbar + la, :nbar] = W_p.transpose(0, 2, 1)
    F0[:, nbar:nbar + la, nbar + la:] = Gamma.T
    F0[:, nbar + la:, nbar:nbar + la] = Gamma
    F0[:, nbar + la:, nbar + la:] -= np.eye(q)
    b_lmi = svec(-F0 - strictness * np.eye(s)).ravel()

    # ---- X ≽ εI: s = svec(X) - svec(εI), i.e. b = -svec(εI), A = -I on the X entries
    iu = np.arange(nx)
    diag_pos = np.array([k * (k + 1) // 2 + k for k in range(nbar)])
    b_x = np.zeros(nx)
    b_x[diag_pos] = -strictness
    # svec(X) in terms of the variables (which are the raw upper entries): √2 off-diagonal
    xscale = np.full(nx, _SQRT2)
    xscale[diag_pos] = 1.0
    rows_all = [rows[keep], rows_lmi + iu]
    cols_all = [cols[keep], iu]
    vals_all = [vals[keep], -xscale]
    b_parts = [b_lmi, b_x]
    cones: list[Any] = [clarabel.PSDTriangleConeT(s)] * n_lmi + [clarabel.PSDTriangleConeT(nbar)]
    n_rows = rows_lmi + nx
    if delta is not None:
        rows_all.append(np.array([n_rows]))
        cols_all.append(np.array([n_var - 1]))
        vals_all.append(np.array([1.0]))
        b_parts.append(np.array([float(delta)]))
        cones = [*cones, clarabel.ZeroConeT(1)]
        n_rows += 1
    A = sp.csc_matrix(
        (np.concatenate(vals_all), (np.concatenate(rows_all), np.concatenate(cols_all))),
        shape=(n_rows, n_var))
    A.sum_duplicates()
    qv = np.zeros(n_var)
    qv[-1] = 1.0
    return LMIFamily(A=A, b=np.concatenate(b_parts), q=qv, cones=cones, n_states=nbar,
                     n_inputs=m, n_params=big_n, n_lmis=n_lmi, lmi_size=s)


def unit_symmetric(n: int) -> FloatArray:
    """The matrices of the ``X`` variables: ``E_ab + E_ba`` (``E_aa`` on the diagonal) for
    the upper entries ``(a, b)`` in svec order, shape ``(n(n+1)/2, n, n)``."""
    pos, _ = svec_index(n)
    out = np.zeros((n * (n + 1) // 2, n, n))
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    out[pos.ravel(), i.ravel(), j.ravel()] = 1.0
    return out


def build_affine_family(
    F0: FloatArray, F_shared: FloatArray, F_local: FloatArray, *, n_states: int,
    n_inputs: int, n_params: int, strictness: float,
) -> LMIFamily:
    r"""Clarabel data of ``F_p(x) = F0_p + Σ_k x_k F_{p,k} ≼ -strictness·I`` and
    ``X ≽ strictness·I`` from the coefficient matrices.

    Parameters
    ----------
    F0 : ndarray, shape (P, S, S)
    F_shared : ndarray, shape (P, K, S, S)
        Coefficients of the shared variables, in the order of :class:`LMIFamily`: the
        upper entries of ``X`` (svec order, :func:`unit_symmetric`), ``Y_1..Y_V``
        (row-major), then ``δ``.
    F_local : ndarray, shape (K_l, S, S)
        Coefficients of variables local to each LMI (one copy per ``p``, placed after
        ``δ``), the same for every ``p`` (the scalings of ``_scaled_relaxation``).
    n_states, n_inputs, n_params : int
        ``n̄``, ``m`` and the number ``V`` of ``Y`` variables.
    strictness : float

    Returns
    -------
    LMIFamily
        With ``q = e_δ``.
    """
    n_lmi, n_sh, size = F_shared.shape[:3]
    n_loc = F_local.shape[0]
    tri = size * (size + 1) // 2
    nbar = n_states
    nx = nbar * (nbar + 1) // 2
    n_var = n_sh + n_lmi * n_loc
    # A[:, k] = svec(F_k) so that b - A x = svec(-F(x) - εI)
    sv_sh = svec(F_shared)  # (P, K, tri)
    p_i, k_i, r_i = np.nonzero(sv_sh)
    rows = [p_i * tri + r_i]
    cols = [k_i]
    vals = [sv_sh[p_i, k_i, r_i]]
    sv_loc = svec(F_local)  # (K_l, tri)
    k_l, r_l = np.nonzero(sv_loc)
    for p in range(n_lmi):
        rows.append(p * tri + r_l)
        cols.append(n_sh + p * n_loc + k_l)
        vals.append(sv_loc[k_l, r_l])
    b_lmi = svec(-F0 - strictness * np.eye(size)).ravel()
    diag_pos = np.array([k * (k + 1) // 2 + k for k in range(nbar)])
    b_x = np.zeros(nx)
    b_x[diag_pos] = -strictness
    xscale = np.full(nx, _SQRT2)
    xscale[diag_pos] = 1.0
    rows.append(n_lmi * tri + np.arange(nx))
    cols.append(np.arange(nx))
    vals.append(-xscale)
    A = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(n_lmi * tri + nx, n_var))
    A.sum_duplicates()
    qv = np.zeros(n_var)
    qv[n_sh - 1] = 1.0
    cones: list[Any] = [clarabel.PSDTriangleConeT(size)] * n_lmi + [
        clarabel.PSDTriangleConeT(nbar)]
    return LMIFamily(A=A, b=np.concatenate([b_lmi, b_x]), q=qv, cones=cones,
                     n_states=nbar, n_inputs=n_inputs, n_params=n_params, n_lmis=n_lmi,
                     lmi_size=size)


def with_gain_condition(family: LMIFamily, cond: GainCondition) -> LMIFamily:
    """Add the gain condition ``X ≽ μI`` (instead of the strictness), ``||Y_b||₂ <= κμ``.

    ``Y_b`` is ``Y_0`` (the first ``Y`` variable, ``K0 X`` of a co-design) or, with
    ``cond.all_gains``, every ``Y`` variable stacked; the norm bound is the PSD cone
    ``[[κμ·I, Y_b], [Y_bᵀ, κμ·I_n̄]] ≽ 0``. With ``cond.mu`` None, ``μ`` is a new last
    variable, ``0 <= μ <= MU_CAP``, ``δ <= cond.delta_max`` and the objective is ``max μ``
    (:class:`~._method_base.GainCondition`). The ``X`` block must be the last rows of
    ``family`` (as both builders here place it).
    """
    nbar, m = family.n_states, family.n_inputs
    nx = nbar * (nbar + 1) // 2
    n_rows0, n_var0 = family.A.shape
    free_mu = cond.mu is None
    n_var = n_var0 + int(free_mu)
    b = family.b.copy()
    diag_pos = np.array([k * (k + 1) // 2 + k for k in range(nbar)])
    x_rows = n_rows0 - nx + diag_pos
    rows_b = (family.n_params if cond.all_gains else 1) * m  # rows of Y_b
    size = rows_b + nbar
    pos, _ = svec_index(size)
    r, c = np.meshgrid(np.arange(rows_b), np.arange(nbar), indexing="ij")
    rows = [pos[r, rows_b + c].ravel()]
    cols = [nx + (r * nbar + c).ravel()]  # Y_b's row R, column c: variable nx + R n̄ + c
    vals = [np.full(rows[0].size, -_SQRT2)]
    blocks = [family.A]
    cones = [*family.cones, clarabel.PSDTriangleConeT(size)]
    if free_mu:
        b[x_rows] = 0.0  # svec(X) - μ·svec(I): the coefficient +1 of μ below
        d_diag = np.array([k * (k + 1) // 2 + k for k in range(size)])
        rows.append(d_diag)
        cols.append(np.full(size, n_var - 1))
        vals.append(np.full(size, -float(cond.kappa)))
        b_cone = np.zeros(size * (size + 1) // 2)
        blocks = [sp.hstack([family.A, sp.csc_matrix(
            (np.ones(nbar), (x_rows, np.full(nbar, 0))), shape=(n_rows0, 1))], format="csc")]
        assert cond.delta_max is not None, "a variable μ needs delta_max"
        i_delta = int(np.flatnonzero(family.q)[0])
        caps = sp.csc_matrix(([1.0, 1.0], ([0, 1], [i_delta, n_var - 1])), shape=(2, n_var))
        q = np.zeros(n_var)
        q[-1] = -1.0
        tail_b = np.array([float(cond.delta_max), MU_CAP])
        cones.append(clarabel.NonnegativeConeT(2))
    else:
        assert cond.mu is not None
        b[x_rows] = -cond.mu
        b_cone = svec(cond.kappa * cond.mu * np.eye(size))
        q = family.q
    extra = sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                          shape=(size * (size + 1) // 2, n_var))
    parts = [*blocks, extra] + ([caps] if free_mu else [])
    b_all = [b, b_cone] + ([tail_b] if free_mu else [])
    return LMIFamily(A=sp.vstack(parts, format="csc"), b=np.concatenate(b_all), q=q,
                     cones=cones, n_states=nbar, n_inputs=m, n_params=family.n_params,
                     n_lmis=family.n_lmis, lmi_size=family.lmi_size)


@dataclass(frozen=True)
class ConicSolution:
    """Outcome of :func:`solve_conic`.

    Attributes
    ----------
    status : str
        Clarabel's status name (``"Solved"``, ``"AlmostSolved"``, ``"PrimalInfeasible"``…).
    x : ndarray
    iterations : int
    solve_time : float
        Clarabel's own solve time (s).
    setup_time : float
        Wall time of the solver object's construction (s).
    """

    status: str
    x: FloatArray
    iterations: int
    solve_time: float
    setup_time: float

    @property
    def solved(self) -> bool:
        """Solved, or solved to Clarabel's reduced tolerances (certified afterwards)."""
        return self.status in ("Solved", "AlmostSolved")


def solve_conic(family: LMIFamily, *, q: FloatArray | None = None,
                settings: dict[str, Any] | None = None) -> ConicSolution:
    """Solve ``min qᵀx s.t. b - Ax ∈ K`` with Clarabel's Python API.

    Parameters
    ----------
    family : LMIFamily
    q : ndarray, optional
        Objective (default ``family.q``).
    settings : dict, optional
        Clarabel settings overriding :data:`DEFAULT_SETTINGS`; ``verbose`` is off unless
        given.
    """
    opts = {**DEFAULT_SETTINGS, "verbose": False, **(settings or {})}
    cfg = clarabel.DefaultSettings()
    for key, value in opts.items():
        setattr(cfg, key, value)
    n = family.n_var
    t0 = time.perf_counter()
    solver = clarabel.DefaultSolver(sp.csc_matrix((n, n)), family.q if q is None else q,
                                    family.A, family.b, family.cones, cfg)
    setup = time.perf_counter() - t0
    sol = solver.solve()
    return ConicSolution(status=str(sol.status).split(".")[-1], x=np.asarray(sol.x),
                         iterations=int(sol.iterations), solve_time=float(sol.solve_time),
                         setup_time=setup)
