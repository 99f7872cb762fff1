"""Result objects of the synthesis routines: statuses, designs and their certificates."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._validation import FloatArray
from ..models import AugmentedSystem, Ellipsoid, PerformanceWeights

__all__ = [
    "DesignStatus",
    "NominalCertificate",
    "NominalDesign",
    "VariableGainCertificate",
    "VariableGainDesign",
]


class DesignStatus(enum.Enum):
    """Outcome of a design.

    Only ``OPTIMAL`` designs carry a certificate that passed; every other status comes with
    a message that says what to try.
    """

    OPTIMAL = "optimal"
    INFEASIBLE = "infeasible"
    SOLVER_FAILED = "solver_failed"
    CERTIFICATE_FAILED = "certificate_failed"


@dataclass(frozen=True, eq=False)
class NominalCertificate:
    """Independent check of a nominal state-feedback gain ``K0``.

    Attributes
    ----------
    success : bool
        Closed loop stable, ``hinf_norm <= gamma * (1 + rtol)`` for a claimed level, the gain
        bound and every requested pole region hold.
    hinf_norm : float
        H∞ norm of ``(Ā0 + B̄0 K0, B̄ω0, C + D K0, Γ)`` by the Hamiltonian iteration, computed
        from ``K0`` alone (no solver output used).
    gamma_certified : float
        Smallest ``γ`` for which the solver's ``X`` satisfies the bounded-real LMI, computed
        from ``X`` and ``K0`` by a Schur complement; ``nan`` without ``X``, ``inf`` when the
        solver's ``X`` sits on the boundary (information only: the norm is verified
        directly).
    poles : ndarray of complex, shape (n̄,)
    x_min_eig, x_condition : float
        Of the Lyapunov matrix ``X`` (``nan`` without ``X``).
    regions_ok : bool
    messages : tuple of str
        Why the certificate failed, if it did.
    """

    success: bool
    hinf_norm: float
    gamma_certified: float
    poles: np.ndarray
    x_min_eig: float
    x_condition: float
    regions_ok: bool
    messages: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """Deprecated alias of :attr:`success` (removed in 0.3)."""
        from .._deprecation import warn_renamed

        warn_renamed("NominalCertificate.passed", "NominalCertificate.success")
        return self.success

    @property
    def max_real_pole(self) -> float:
        """Largest real part of the closed-loop poles (negative when stable)."""
        return float(np.max(self.poles.real))


@dataclass(frozen=True, eq=False)
class NominalDesign:
    """A nominal H∞ state-feedback design (Step 1 of the paper's algorithm).

    Attributes
    ----------
    status : DesignStatus
    message : str
    K : ndarray, shape (m, n̄)
        The gain, ``u = K x̄``; ``nan``-filled unless ``status`` is OPTIMAL.
    gamma : float
        The certified attenuation level (the certificate's, not the solver's).
    gamma_min : float
        The smallest level found for this problem and these constraints (the infimum of
        the LMI or of the Riccati γ-iteration); ``gamma >= gamma_min``.
    X : ndarray, shape (n̄, n̄) or None
        Lyapunov matrix ``X = P⁻¹`` of the LMI method (``None`` for Riccati).
    P : ndarray, shape (n̄, n̄) or None
    method : str
        ``"lmi"`` or ``"riccati"``.
    certificate : NominalCertificate or None
    info : dict
        Solver statistics (times, iterations, solver's own objective).
    """

    status: DesignStatus
    message: str
    K: FloatArray
    gamma: float
    gamma_min: float
    X: FloatArray | None
    P: FloatArray | None
    method: str
    certificate: NominalCertificate | None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def gain_norm(self) -> float:
        """``||K||₂`` (``nan`` if not recorded)."""
        return float(self.info.get("gain_norm", float("nan")))

    @property
    def bandwidth(self) -> float:
        """Largest closed-loop pole modulus of the nominal loop, rad/s (``nan`` if not
        recorded): a sampled controller needs ``bandwidth · h`` well below 1."""
        return float(self.info.get("bandwidth", float("nan")))

    @property
    def warnings(self) -> tuple[str, ...]:
        """Warnings of the design (a loop too fast for the given ``sample_time``)."""
        return tuple(self.info.get("warnings", ()))

    @property
    def success(self) -> bool:
        """Whether the design is usable (status OPTIMAL, certificate passed)."""
        return self.status is DesignStatus.OPTIMAL

    def closed_loop(self, aug: AugmentedSystem, weights: PerformanceWeights) -> Any:
        """The nominal closed loop ``u = K x̄`` as a ``control.StateSpace``.

        A nominal design does not keep its plant, so pass the ``aug`` and ``weights`` it
        was designed for. Inputs ``r[j]``, ``omega[k]``; outputs ``z[i]``, ``y[j]``,
        ``u[k]`` (see :func:`~adaptive_hinf.synthesis.closed_loop_statespace`). Needs
        python-control (``pip install 'adaptive-hinf[control]'``).
        """
        from .closed_loop import closed_loop_statespace

        return closed_loop_statespace(aug, weights, self.K, name="nominal_closed_loop")


@dataclass(frozen=True, eq=False)
class VariableGainCertificate:
    """Independent check of the variable gains of Theorem 1 at every corner pair.

    Computed from ``X``, ``K0`` and ``K1..KN`` alone, with NumPy, at *all* ``2^N × 2^N``
    corner pairs ``(θ, θ̂)`` of the bounding box (not only those the solver was given),
    so that the pruning of redundant corners is checked too.

    Attributes
    ----------
    success : bool
    gamma_certified : float
        ``sqrt(max_corners δ_min)`` where ``δ_min`` is the smallest ``γ²`` for which LMI (16)
        holds at that corner with this ``X`` (Schur complement on the ``-γ²I`` block);
        LMI (16) holds strictly for every ``γ > gamma_certified``.
    gamma_checked : float
        The level at which the full LMI (16) was assembled and its eigenvalues taken.
    lmi_max_eig : ndarray, shape (n_pairs,)
        Largest eigenvalue of LMI (16) at ``gamma_checked`` per corner pair (must be < 0).
    theta, theta_hat : ndarray, shape (n_pairs, N)
        The corner pairs, in the order of ``lmi_max_eig``.
    frozen_hinf : ndarray, shape (n_pairs,)
        H∞ norm of the frozen system ``(Ā(θ̂) + B̄(θ̂)K0 + B̄(θ)Σθ̂_iK_i, B̄ω(θ), C + DK(θ̂), Γ)``
        per corner pair, each ``<= gamma_certified`` by the common Lyapunov function.
    frozen_max_real_pole : ndarray, shape (n_pairs,)
    x_min_eig, x_condition : float
    nominal : NominalCertificate
        The certificate of ``K0`` alone on the nominal plant.
    messages : tuple of str
    """

    success: bool
    gamma_certified: float
    gamma_checked: float
    lmi_max_eig: FloatArray
    theta: FloatArray
    theta_hat: FloatArray
    frozen_hinf: FloatArray
    frozen_max_real_pole: FloatArray
    x_min_eig: float
    x_condition: float
    nominal: NominalCertificate
    messages: tuple[str, ...] = ()

    @property
    def passed(self) -> bool:
        """Deprecated alias of :attr:`success` (removed in 0.3)."""
        from .._deprecation import warn_renamed

        warn_renamed("VariableGainCertificate.passed", "VariableGainCertificate.success")
        return self.success

    @property
    def n_pairs(self) -> int:
        """Number of corner pairs checked."""
        return int(self.lmi_max_eig.shape[0])

    @property
    def worst_margin(self) -> float:
        """``-max λ_max(LMI 16)`` over the corner pairs (positive when all hold)."""
        return float(-np.max(self.lmi_max_eig))


@dataclass(frozen=True, eq=False)
class VariableGainDesign:
    """The variable-gain design of Theorem 1 (Step 2), ``K(θ̂) = K0 + Σ θ̂_i K_i``.

    Attributes
    ----------
    status : DesignStatus
    message : str
    aug : AugmentedSystem
    ellipsoid : Ellipsoid
    weights : PerformanceWeights
    K0 : ndarray, shape (m, n̄)
    K : ndarray, shape (N, m, n̄)
        ``K_i = Y_i X⁻¹`` (the paper prints ``Y_i X``, a typo).
    X, P : ndarray, shape (n̄, n̄)
        ``P = X⁻¹``, the Lyapunov matrix used by the adaptive law (17).
    gamma : float
        The certified level (``certificate.gamma_certified``).
    gamma_solver : float
        ``sqrt(δ)`` as reported by the solver.
    n_lmis : int
        Number of corner-pair LMIs given to the solver (after pruning).
    n_pairs_total : int
        ``4^N``, the number before pruning.
    certificate : VariableGainCertificate or None
    info : dict
    """

    status: DesignStatus
    message: str
    aug: AugmentedSystem
    ellipsoid: Ellipsoid
    weights: PerformanceWeights
    K0: FloatArray
    K: FloatArray
    X: FloatArray
    P: FloatArray
    gamma: float
    gamma_solver: float
    n_lmis: int
    n_pairs_total: int
    certificate: VariableGainCertificate | None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """Whether the design is usable (status OPTIMAL, certificate passed)."""
        return self.status is DesignStatus.OPTIMAL

    @property
    def gain_norm(self) -> float:
        """``||K0||₂`` of a co-designed ``K0`` (``nan`` when ``K0`` was given)."""
        return float(self.info.get("gain_norm", float("nan")))

    @property
    def bandwidth(self) -> float:
        """Largest pole modulus of the nominal loop ``Ā0 + B̄0 K0``, rad/s, for a co-designed
        ``K0`` (``nan`` when ``K0`` was given)."""
        return float(self.info.get("bandwidth", float("nan")))

    @property
    def warnings(self) -> tuple[str, ...]:
        """Warnings of the design (a co-designed ``K0`` too fast for
        ``VariableGainOptions.sample_time``, default 1 ms)."""
        return tuple(self.info.get("warnings", ()))

    def gain(self, theta_hat: FloatArray) -> FloatArray:
        """``K(θ̂) = K0 + Σ θ̂_i K_i``, shape (m, n̄)."""
        th = np.asarray(theta_hat, dtype=np.float64).reshape(-1)
        return self.K0 + np.tensordot(th, self.K, axes=1)

    def closed_loop(
        self,
        theta: FloatArray | None = None,
        theta_hat: FloatArray | None = None,
        *,
        form: str = "plant",
    ) -> Any:
        r"""The frozen closed loop at ``(θ, θ̂)`` as a ``control.StateSpace``.

        Parameters
        ----------
        theta, theta_hat : array_like, shape (N,), optional
            The true parameter and the frozen estimate (zero if omitted).
        form : {"plant", "lmi16"}
            ``"plant"``: ``A = Ā(θ) + B̄(θ) K(θ̂)``, the plant at ``θ`` under the gain
            the adaptive law would apply with the estimate frozen at ``θ̂``. ``"lmi16"``:
            the system of LMI (16) at the corner pair, whose H∞ norm is the certificate's
            ``frozen_hinf`` (equal to ``"plant"`` when ``θ = θ̂``).

        Returns
        -------
        control.StateSpace
            State ``x̄ = [∫e; x]``; inputs ``r[j]``, ``omega[k]``; outputs ``z[i]``
            (eq 11), ``y[j]``, ``u[k]``. Needs python-control
            (``pip install 'adaptive-hinf[control]'``).
        """
        from .closed_loop import closed_loop_statespace

        return closed_loop_statespace(self.aug, self.weights, self.K0, self.K, theta,
                                      theta_hat, form=form,  # type: ignore[arg-type]
                                      name="closed_loop")

    def nominal_closed_loop(self) -> Any:
        """The nominal loop ``θ = θ̂ = 0`` (gain ``K0``) as a ``control.StateSpace``.

        Same signals as :meth:`closed_loop`. Needs python-control.
        """
        from .closed_loop import closed_loop_statespace

        return closed_loop_statespace(self.aug, self.weights, self.K0,
                                      name="nominal_closed_loop")
