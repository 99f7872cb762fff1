"""Base class of the OBE identifiers: validation, state, safeguards and bookkeeping.

The template method: :meth:`OBEIdentifier.update` (one sample) and
:meth:`OBEIdentifier.fit` (a batch) validate their input and call the same private
``_process`` per sample, which computes the prediction error ``e = y − φᵀθ`` and
``G = φᵀPφ``, tests for an empty intersection and a degenerate regressor, and hands the
maths to the subclass's ``_update_impl``. The subclass returns the new state or ``None``
(no update); the base symmetrises, checks definiteness and keeps the history.
"""

from __future__ import annotations

import abc
import logging
import math
from dataclasses import dataclass, field
from typing import Any, Literal, Self

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix, as_vector, check_symmetric
from ._noise_bound import consistency_ratio
from ._result import (
    IdentificationStatus,
    SampleStatus,
    SetMembershipResult,
    log_unit_ball,
)

__all__ = ["OBEIdentifier", "OBEOptions", "OBEStep", "as_noise_bounds"]

logger = logging.getLogger(__name__)

_ON_EMPTY = ("stop", "skip")


@dataclass(frozen=True)
class OBEOptions:
    """Options shared by the OBE identifiers (the package's ``*Options`` convention).

    Parameters
    ----------
    noise_inflation : float
        Relative inflation of every noise bound, ``γ_k ← (1 + noise_inflation) γ_k``. A
        small value (1e-9) keeps round-off from excluding the true parameter when the noise
        reaches its bound exactly. Default 0.
    degenerate_tol : float
        A sample with ``φᵀPφ <= degenerate_tol · ||φ||² · tr(P)`` is skipped as
        degenerate (status ``DEGENERATE``). Default 1e-14.
    on_empty : {"stop", "skip"}
        After a sample whose strip misses the ellipsoid: ``"stop"`` ignores every later
        sample (status ``NOT_PROCESSED``; the result names the sample), ``"skip"`` treats it
        as an outlier and goes on. The result's status is ``EMPTY_INTERSECTION`` either way.
    keep_history : bool
        Keep the centre and shape after every sample (memory ``O(n m²)``). Default True.
    rank_rtol : float
        Relative tolerance of the excitation test at the end: directions ``v`` with
        ``vᵀ P0^{1/2} (Σ φφᵀ/γ²) P0^{1/2} v <= rank_rtol · max`` are reported as unexcited.
    check_consistency : bool
        Default True. An ellipsoid only bounds the consistent set from outside, so a
        sample can cut it while the data (every strip together) admit no parameter at all.
        With this option the identifier keeps the samples (memory ``O(n m)``) and
        :meth:`OBEIdentifier.result` tests them: the centre as a witness, else the
        linear program of :func:`smallest_noise_bound`; if the smallest admissible bound
        exceeds the given one the status is ``EMPTY_INTERSECTION``, never ``SUCCESS``.
        The test concerns the strips; the prior ellipsoid is not part of it.
    """

    noise_inflation: float = 0.0
    degenerate_tol: float = 1e-14
    on_empty: Literal["stop", "skip"] = "stop"
    keep_history: bool = True
    rank_rtol: float = 1e-9
    check_consistency: bool = True

    def __post_init__(self) -> None:
        if not (math.isfinite(self.noise_inflation) and self.noise_inflation >= 0):
            raise ParameterError(f"noise_inflation must be >= 0; got {self.noise_inflation}")
        if not (math.isfinite(self.degenerate_tol) and self.degenerate_tol >= 0):
            raise ParameterError(f"degenerate_tol must be >= 0; got {self.degenerate_tol}")
        if self.on_empty not in _ON_EMPTY:
            raise ParameterError(f"on_empty must be one of {_ON_EMPTY}; got {self.on_empty!r}")
        if not (math.isfinite(self.rank_rtol) and 0 < self.rank_rtol < 1):
            raise ParameterError(f"rank_rtol must be in (0, 1); got {self.rank_rtol}")


@dataclass(frozen=True)
class OBEStep:
    """New state returned by ``_update_impl``: ``θ_k``, ``P_k``, ``σ_k²``, ``log det P_k``."""

    theta: FloatArray
    P: FloatArray
    sigma2: float
    logdet: float


@dataclass
class _History:
    """Per-sample records as blocks of rows (one row per sample), so that a backend that
    processes a batch appends it in one piece; ``log_volumes`` has one row more (the
    prior's)."""

    centers: list[FloatArray] = field(default_factory=list)
    shapes: list[FloatArray] = field(default_factory=list)
    log_volumes: list[FloatArray] = field(default_factory=list)
    status: list[np.ndarray] = field(default_factory=list)
    n_samples: int = 0

    def add(self, status: np.ndarray | None, log_volumes: FloatArray,
            centers: FloatArray | None, shapes: FloatArray | None) -> None:
        """Append a block: ``status`` (k,), ``log_volumes`` (k,), ``centers`` (k, m) and
        ``shapes`` (k, m, m) or ``None`` without history."""
        if status is not None:
            self.status.append(status)
            self.n_samples += int(status.shape[0])
        self.log_volumes.append(log_volumes)
        if centers is not None and shapes is not None:
            self.centers.append(centers)
            self.shapes.append(shapes)

    def statuses(self) -> np.ndarray:
        """All sample statuses, shape (n,), int8."""
        if not self.status:
            return np.zeros(0, dtype=np.int8)
        return np.concatenate(self.status).astype(np.int8)


def as_noise_bounds(gamma: ArrayLike, n: int) -> FloatArray:
    """Validate a noise bound, scalar or per sample, and return shape ``(n,)``.

    Raises
    ------
    ParameterError
        If a bound is not positive (a zero bound would make every strip a hyperplane).
    """
    g = as_vector(gamma, "gamma")
    if g.shape[0] == 1:
        g = np.full(n, g[0])
    if g.shape[0] != n:
        raise DimensionError(f"gamma must be a scalar or have shape ({n},); got {g.shape}")
    if np.any(g <= 0):
        k = int(np.argmax(g <= 0))
        raise ParameterError(
            f"the noise bound gamma must be > 0; gamma[{k}] = {g[k]}. A zero or negative "
            "bound admits no noise at all; use a small positive bound instead.")
    return g


class OBEIdentifier(abc.ABC):
    r"""Optimal bounding ellipsoid identification of ``y_k = φ_kᵀθ + v_k, |v_k| <= γ_k``.

    The membership set is kept as ``E_k = {θ : (θ − θ_k)ᵀ P_k⁻¹ (θ − θ_k) <= σ_k²}``.

    Parameters
    ----------
    center : array_like, shape (m,)
        Centre of the prior ellipsoid, which must contain the true parameter.
    shape : array_like, shape (m, m)
        Shape ``S_0`` of the prior ellipsoid (``P_0 = S_0``, ``σ_0² = 1``), symmetric
        positive definite.
    options : OBEOptions, optional
    parameter_names : sequence of str, optional
    """

    #: Name used in results.
    method_name: str = "obe"

    def __init__(
        self,
        center: ArrayLike,
        shape: ArrayLike,
        *,
        options: OBEOptions | None = None,
        parameter_names: tuple[str, ...] | list[str] = (),
    ) -> None:
        c = as_vector(center, "center")
        m = c.shape[0]
        if m == 0:
            raise DimensionError("center must have at least one entry")
        s = check_symmetric(as_matrix(shape, "shape", (m, m)), "shape", rtol=1e-9)
        try:
            chol = np.linalg.cholesky(s)
        except np.linalg.LinAlgError as err:
            raise ParameterError(
                "shape must be positive definite (the prior ellipsoid needs a volume)"
            ) from err
        self.options = options if options is not None else OBEOptions()
        names = tuple(parameter_names)
        if names and len(names) != m:
            raise DimensionError(f"parameter_names must have {m} entries; got {len(names)}")
        self.parameter_names = names or tuple(f"theta{i + 1}" for i in range(m))
        self._m = m
        self._theta = c.copy()
        self._P = s.copy()
        self._sigma2 = 1.0
        self._logdet = 2.0 * float(np.sum(np.log(np.diag(chol))))
        self._prior_sqrt = chol
        self._information = np.zeros((m, m))
        self._failed_sample: int | None = None
        self._n_empty = 0
        self._history = _History()
        self._run_lo = np.full(m, -np.inf)
        self._run_hi = np.full(m, np.inf)
        self._samples: list[tuple[FloatArray, FloatArray, FloatArray]] = []
        self._consistency_cache: tuple[int, float] | None = None
        self._record(None)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_box(
        cls,
        lower: ArrayLike,
        upper: ArrayLike,
        **options: Any,
    ) -> Self:
        """Prior ellipsoid through the corners of the box ``[lower, upper]``.

        The ellipsoid ``{θ : Σ_i (θ_i − c_i)² / h_i² <= m}`` (``h`` the half widths)
        contains the box, so every parameter in the box is in the prior. Other options are
        passed on to the constructor.
        """
        lo = as_vector(lower, "lower")
        hi = as_vector(upper, "upper", lo.shape[0])
        if np.any(hi <= lo):
            raise ParameterError(f"upper must exceed lower componentwise; got {lo}, {hi}")
        h = 0.5 * (hi - lo)
        return cls(0.5 * (hi + lo), np.diag(lo.shape[0] * h * h), **options)

    # ------------------------------------------------------------------ state
    @property
    def dim(self) -> int:
        """Number of parameters ``m``."""
        return self._m

    @property
    def center(self) -> FloatArray:
        """Current centre ``θ_k`` (a copy)."""
        return self._theta.copy()

    @property
    def shape(self) -> FloatArray:
        """Current shape ``σ_k² P_k`` (a copy)."""
        return self._sigma2 * self._P

    @property
    def sigma2(self) -> float:
        """Current ``σ_k²``."""
        return self._sigma2

    @property
    def n_samples(self) -> int:
        """Samples offered so far."""
        return self._history.n_samples

    def _log_volume(self) -> float:
        return log_unit_ball(self._m) + 0.5 * (self._m * math.log(self._sigma2)
                                                + self._logdet)

    def _record(self, status: SampleStatus | None) -> None:
        half = np.sqrt(self._sigma2 * np.diag(self._P))
        np.maximum(self._run_lo, self._theta - half, out=self._run_lo)
        np.minimum(self._run_hi, self._theta + half, out=self._run_hi)
        keep = self.options.keep_history
        self._history.add(None if status is None else np.array([int(status)], dtype=np.int8),
                          np.array([self._log_volume()]),
                          self._theta[None, :].copy() if keep else None,
                          (self._sigma2 * self._P)[None] if keep else None)

    # ------------------------------------------------------------------ template
    def update(self, phi: ArrayLike, y: float, gamma: float) -> SampleStatus:
        """Process one sample ``(φ_k, y_k)`` with noise bound ``γ_k``.

        Parameters
        ----------
        phi : array_like, shape (m,)
        y : float
        gamma : float
            ``> 0``.

        Returns
        -------
        SampleStatus
            What the sample did.

        Raises
        ------
        NonFiniteError, DimensionError, ParameterError
            For NaN/inf input, a wrong shape or a non-positive noise bound.
        """
        ph = as_vector(phi, "phi", self._m)
        yy = as_vector(y, "y", 1)[0]
        g = as_noise_bounds(gamma, 1)[0]
        self._keep_samples(ph[None, :], np.array([yy]), np.array([g]))
        return self._process(ph, float(yy), float(g))

    def _keep_samples(self, Phi: FloatArray, y: FloatArray, gamma: FloatArray) -> None:
        if self.options.check_consistency:
            self._samples.append((Phi, y, gamma * (1.0 + self.options.noise_inflation)))

    def fit(self, Phi: ArrayLike, y: ArrayLike, gamma: ArrayLike) -> SetMembershipResult:
        """Process a batch of samples in order and return :meth:`result`.

        Parameters
        ----------
        Phi : array_like, shape (n, m)
            One regressor per row.
        y : array_like, shape (n,)
        gamma : float or array_like, shape (n,)
            Noise bound(s), ``> 0``.
        """
        ph = as_matrix(Phi, "Phi", (None, self._m))
        n = ph.shape[0]
        yy = as_vector(y, "y", n)
        g = as_noise_bounds(gamma, n)
        self._keep_samples(ph, yy, g)
        self._fit_batch(ph, yy, g)
        return self.result()

    def _fit_batch(self, Phi: FloatArray, y: FloatArray, gamma: FloatArray) -> None:
        """Process validated samples in order (a backend may replace this loop)."""
        for k in range(Phi.shape[0]):
            self._process(Phi[k], float(y[k]), float(gamma[k]))

    def _process(self, phi: FloatArray, y: float, gamma: float) -> SampleStatus:
        k = self.n_samples
        status = self._classify_and_update(phi, y, gamma, k)
        if status is SampleStatus.EMPTY:
            self._n_empty += 1
            if self._failed_sample is None:
                self._failed_sample = k
                logger.info("sample %d contradicts the noise bound", k)
        elif status is not SampleStatus.NOT_PROCESSED:
            self._information += np.outer(phi, phi) / (gamma * gamma)
        self._record(status)
        return status

    def _classify_and_update(self, phi: FloatArray, y: float, gamma: float, k: int
                             ) -> SampleStatus:
        if self._failed_sample is not None and self.options.on_empty == "stop":
            return SampleStatus.NOT_PROCESSED
        gamma = gamma * (1.0 + self.options.noise_inflation)
        Pphi = self._P @ phi
        G = float(phi @ Pphi)
        e = y - float(phi @ self._theta)
        if abs(e) > gamma + math.sqrt(max(self._sigma2 * G, 0.0)):
            return SampleStatus.EMPTY
        scale = float(phi @ phi) * float(np.trace(self._P))
        if G <= self.options.degenerate_tol * scale or G <= 0.0:
            return SampleStatus.DEGENERATE
        step = self._update_impl(phi, Pphi, G, e, gamma)
        if step is None:
            return SampleStatus.UNINFORMATIVE
        P = 0.5 * (step.P + step.P.T)
        if (not math.isfinite(step.sigma2) or step.sigma2 <= 0.0
                or not np.all(np.isfinite(P)) or np.any(np.diag(P) <= 0.0)
                or not math.isfinite(step.logdet)):
            # A strip tangent to the ellipsoid (a one-point intersection within round-off)
            # or a loss of definiteness: keeping the old, larger ellipsoid stays sound.
            logger.debug("sample %d: degenerate update rejected (sigma2=%g)", k, step.sigma2)
            return SampleStatus.DEGENERATE
        self._theta = step.theta
        self._P = P
        self._sigma2 = float(step.sigma2)
        self._logdet = float(step.logdet)
        return SampleStatus.UPDATED

    @abc.abstractmethod
    def _update_impl(self, phi: FloatArray, Pphi: FloatArray, G: float, e: float,
                     gamma: float) -> OBEStep | None:
        """The recursion: the new state, or ``None`` when the criterion says no update."""

    # ------------------------------------------------------------------ result
    def _method(self) -> str:
        return self.method_name

    def _unexcited(self) -> FloatArray:
        # Information in the metric of the prior: L0ᵀ (Σ φφᵀ/γ²) L0 with P0 = L0 L0ᵀ.
        L0 = self._prior_sqrt
        info = L0.T @ self._information @ L0
        w, v = np.linalg.eigh(0.5 * (info + info.T))
        top = float(w[-1]) if w.size else 0.0
        if top <= 0.0:
            dirs = np.eye(self._m)
        else:
            dirs = v[:, w <= self.options.rank_rtol * top]
        if dirs.shape[1] == 0:
            return np.zeros((self._m, 0))
        # Back to parameter coordinates: L0ᵀ M L0 v = 0 iff M (L0 v) = 0.
        back = L0 @ dirs
        q, _ = np.linalg.qr(back)
        return np.asarray(q, dtype=np.float64)

    def _describe(self, direction: FloatArray) -> str:
        order = np.argsort(-np.abs(direction))
        terms = [f"{direction[i]:+.3g}·{self.parameter_names[i]}" for i in order
                 if abs(direction[i]) > 1e-3 * np.max(np.abs(direction))]
        return " ".join(terms)

    def _data_ratio(self) -> float:
        """``γ*/γ`` of the kept samples (``nan`` when the centre is a witness), cached."""
        n = self.n_samples
        if self._consistency_cache is not None and self._consistency_cache[0] == n:
            return self._consistency_cache[1]
        Phi = np.concatenate([b[0] for b in self._samples])
        y = np.concatenate([b[1] for b in self._samples])
        g = np.concatenate([b[2] for b in self._samples])
        ratio, _ = consistency_ratio(Phi, y, g, self._theta)
        self._consistency_cache = (n, ratio)
        return ratio

    def result(self) -> SetMembershipResult:
        """Snapshot of the current set, its history and the status of the run."""
        h = self._history
        n = h.n_samples
        codes = h.statuses()
        unexcited = self._unexcited() if n else np.zeros((self._m, 0))
        ratio = (self._data_ratio() if n and self._failed_sample is None
                 and self.options.check_consistency else math.nan)
        if n == 0:
            status, message = IdentificationStatus.NO_DATA, "no sample was given"
        elif ratio > 1.0 + 1e-9:
            status = IdentificationStatus.EMPTY_INTERSECTION
            message = (
                f"the data admit no parameter at this noise bound: the smallest admissible "
                f"bound is {ratio:.6g} times the given one (linear program over all {n} "
                "samples), although no single sample missed the ellipsoid (an outer bound). "
                "Enlarge gamma (see smallest_noise_bound) or remove outliers.")
        elif self._failed_sample is not None:
            status = IdentificationStatus.EMPTY_INTERSECTION
            k = self._failed_sample
            message = (
                f"sample {k} contradicts the noise bound: its strip |y - phi^T theta| <= "
                f"gamma misses the ellipsoid ({self._n_empty} such sample(s)). The noise "
                "bound is too small, the data hold an outlier, or the prior set excludes "
                "the true parameter; enlarge gamma or the prior, or use on_empty='skip'.")
        elif unexcited.shape[1] > 0:
            status = IdentificationStatus.RANK_DEFICIENT
            described = "; ".join(self._describe(unexcited[:, j])
                                  for j in range(unexcited.shape[1]))
            message = (
                f"the regressors do not excite {unexcited.shape[1]} direction(s) of the "
                f"parameter space ({described}); along them the set is only the prior. "
                "Excite the system differently, or remove or lump the parameters.")
        else:
            status = IdentificationStatus.SUCCESS
            count = np.bincount(codes, minlength=len(SampleStatus))
            message = (f"{n} samples: {count[SampleStatus.UPDATED]} updates, "
                       f"{count[SampleStatus.UNINFORMATIVE]} uninformative, "
                       f"{count[SampleStatus.DEGENERATE]} degenerate")
        keep = self.options.keep_history
        return SetMembershipResult(
            center=self._theta.copy(),
            shape=self._sigma2 * self._P,
            status=status,
            message=message,
            failed_sample=self._failed_sample,
            sample_status=codes,
            log_volumes=np.concatenate(h.log_volumes),
            centers=np.concatenate(h.centers) if keep else None,
            shapes=np.concatenate(h.shapes) if keep else None,
            unexcited_directions=unexcited,
            running_intervals=np.column_stack([self._run_lo, self._run_hi]),
            parameter_names=self.parameter_names,
            method=self._method(),
        )
