"""Base of the fixed-step explicit Runge-Kutta integrators: a Butcher tableau and one step."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ..._validation import FloatArray

__all__ = ["ButcherTableau", "FixedStepIntegrator", "StageFunction"]

#: ``f(j, y)``: the derivative at stage ``j``, i.e. at time ``t + nodes[j]·dt``.
StageFunction = Callable[[int, FloatArray], FloatArray]


@dataclass(frozen=True)
class ButcherTableau:
    r"""The coefficients of an explicit Runge-Kutta method.

    Stage ``j`` evaluates ``k_j = f(t + c_j h, y + h Σ_{i<j} a_{ji} k_i)``; the step is
    ``y⁺ = y + (h / d) Σ_j w_j k_j``, i.e. the weights are ``b_j = w_j / d``.

    Attributes
    ----------
    c : tuple of float, length s
        Nodes (``c_0 = 0``).
    a : tuple of tuple of float
        Row ``j`` holds ``a_{j0} .. a_{j,j-1}`` (row 0 is empty).
    weights : tuple of float, length s
        ``w_j`` (integers for the classical methods).
    denominator : float
        ``d``.

    Notes
    -----
    The arithmetic order is part of the definition (so that every back-end rounds alike):
    a stage adds ``(a_{ji} h) k_i`` for the non-zero ``a_{ji}`` in order; the update sums
    runs of consecutive equal weights first, ``Σ_runs w (k_i + … + k_j)`` from left to
    right, then scales by ``h / d``. For RK4 this is
    ``y + (h/6)(k1 + 2(k2 + k3) + k4)``.
    """

    c: tuple[float, ...]
    a: tuple[tuple[float, ...], ...]
    weights: tuple[float, ...]
    denominator: float

    @property
    def stages(self) -> int:
        """``s``."""
        return len(self.c)

    def matrix(self) -> FloatArray:
        """``A`` as a dense strictly lower-triangular array, shape ``(s, s)``."""
        out = np.zeros((self.stages, self.stages))
        for j, row in enumerate(self.a):
            out[j, :len(row)] = row
        return out

    def weight_runs(self) -> tuple[tuple[float, int, int], ...]:
        """``(w, first, stop)`` for each run of consecutive equal weights."""
        runs: list[tuple[float, int, int]] = []
        for j, w in enumerate(self.weights):
            if runs and runs[-1][0] == w:
                runs[-1] = (w, runs[-1][1], j + 1)
            else:
                runs.append((w, j, j + 1))
        return tuple(runs)

    def stability_function(self, z: complex | np.ndarray) -> np.ndarray:
        r"""``R(z) = 1 + z bᵀ (I - zA)⁻¹ 1``: one step on ``ẏ = λy`` multiplies by ``R(hλ)``.

        For an explicit method ``A`` is nilpotent, so ``R(z) = 1 + Σ_k z^k bᵀ A^{k-1} 1``.
        """
        zz = np.asarray(z, dtype=np.complex128)
        a = self.matrix()
        b = np.asarray(self.weights, dtype=np.float64) / self.denominator
        out = np.ones_like(zz)
        vec = np.ones(self.stages)
        power = np.ones_like(zz)
        for _ in range(self.stages):
            power = power * zz
            out = out + power * float(b @ vec)
            vec = a @ vec
        return np.asarray(out)


class FixedStepIntegrator:
    """An explicit Runge-Kutta method with a fixed step size, given by its tableau.

    Subclasses only declare ``name``, ``order`` and ``tableau``; :meth:`step` is the one
    generic explicit step (also compiled by the numba back-end from the same tableau).
    The derivative at the first stage, ``k1 = f(0, y)``, is passed in by the caller: the
    simulator computes it anyway when it logs the input at the grid point.

    Attributes
    ----------
    name : str
        The option string, e.g. ``"rk4"``.
    order : int
        Classical order of convergence.
    tableau : ButcherTableau
    nodes : tuple of float
        Stage times ``c_j`` as fractions of the step (``tableau.c``).
    """

    name: ClassVar[str]
    order: ClassVar[int]
    tableau: ClassVar[ButcherTableau]
    nodes: ClassVar[tuple[float, ...]]

    #: Per stage, its non-zero ``(i, a_ji)`` in order; and the weight runs (from the tableau).
    _stage_terms: ClassVar[tuple[tuple[tuple[int, float], ...], ...]]
    _runs: ClassVar[tuple[tuple[float, int, int], ...]]

    def __init_subclass__(cls, **kwargs: object) -> None:
        super().__init_subclass__(**kwargs)
        tab = cls.tableau
        cls.nodes = tab.c
        cls._stage_terms = tuple(tuple((i, a) for i, a in enumerate(row) if a != 0.0)
                                 for row in tab.a)
        cls._runs = tab.weight_runs()

    def step(self, f: StageFunction, y: FloatArray, dt: float, k1: FloatArray) -> FloatArray:
        """Advance ``y`` by one step of size ``dt`` (the order of operations of the tableau).

        Parameters
        ----------
        f : callable
            ``f(j, y_j)``, the derivative at stage ``j``.
        y : ndarray
            State at the start of the step (not modified).
        dt : float
        k1 : ndarray
            ``f(0, y)``.

        Returns
        -------
        ndarray
            State at the end of the step.
        """
        # the tableau's order of operations, its structure read once per class
        ks = [k1]
        for j, terms in enumerate(self._stage_terms[1:], start=1):
            yj = y
            for i, a in terms:
                yj = yj + (a * dt) * ks[i]
            ks.append(f(j, yj))
        total = None
        for w, first, stop in self._runs:
            part = ks[first]
            for i in range(first + 1, stop):
                part = part + ks[i]
            term = part if w == 1.0 else w * part
            total = term if total is None else total + term
        return y + (dt / self.tableau.denominator) * total  # type: ignore[operator]

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"
