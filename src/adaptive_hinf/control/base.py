"""The interface shared by every state-feedback law ``u = K(·) x̄``."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

from numpy.typing import ArrayLike

from .._exceptions import ParameterError
from .._validation import FloatArray, as_vector

__all__ = ["LawArrays", "StateFeedbackLaw"]


class LawArrays(NamedTuple):
    r"""The arrays of a variable-gain law ``u = (K0 + Σ θ̂_i K_i) x̄`` (eq 17), for kernels.

    Attributes
    ----------
    adaptive : bool
        Whether ``θ̂`` follows law (17) (else ``θ̂`` stays ``theta_hat0`` and ``u = K0 x̄``).
    G : ndarray, shape (N n̄, n̄)
        ``G[i n̄ + j, c] = (P M_i)[c, j]``, so that ``g_i = Σ_j (G x̄)_{i n̄ + j} x̄_j``.
    Kall : ndarray, shape ((N + 1) m, n̄)
        ``[K0; K_1; …; K_N]`` (only ``K0`` for a fixed gain).
    sigma : ndarray, shape (N, N)
    hold_factor, layer_factor : float
        ``hold_tol · s`` and ``β · s`` of :class:`~adaptive_hinf.control.AdaptiveLaw`.
    theta_hat0 : ndarray, shape (N,)
    """

    adaptive: bool
    G: FloatArray
    Kall: FloatArray
    sigma: FloatArray
    hold_factor: float
    layer_factor: float
    theta_hat0: FloatArray


class StateFeedbackLaw(ABC):
    r"""A (possibly switching) state-feedback law on the augmented state ``x̄ = [∫e; x]``.

    A law maps the augmented state and a small *memory* vector to an input and the next
    memory: ``(u, memory') = law(x̄, memory)``. The memory is what the law must remember
    between evaluations; for the adaptive law (17) it is the estimate ``θ̂(t⁻)`` that is
    held when the regressor vanishes, for a fixed gain it is a constant vector.

    The simulator and the sampled controller treat every law alike through this class.
    The public :meth:`__call__` validates its arguments and calls :meth:`_evaluate`,
    which does the maths only; inner loops that have validated once call
    :meth:`_evaluate` directly (template method).

    Attributes
    ----------
    n_states : int
        ``n̄ = p + n``, the size of ``x̄``.
    n_inputs : int
        ``m``.
    n_params : int
        Size of the logged estimate :meth:`theta_hat` (``N``; may be 0).
    """

    @property
    @abstractmethod
    def n_states(self) -> int:
        """``n̄``, the size of the augmented state."""

    @property
    @abstractmethod
    def n_inputs(self) -> int:
        """``m``, the number of inputs."""

    @property
    @abstractmethod
    def n_params(self) -> int:
        """``N``, the size of the estimate returned by :meth:`theta_hat`."""

    @property
    def C1(self) -> FloatArray | None:
        """The tracked output ``y = C1 x`` of the plant the law was designed for, shape
        ``(p, n)``, or ``None`` when the law does not know its plant (this default).

        :class:`~adaptive_hinf.control.SampledController` takes it from here, so that what
        the design holds is not asked for again.
        """
        return None

    @abstractmethod
    def initial_memory(self) -> FloatArray:
        """The memory at ``t = 0`` (a fresh array the caller may keep)."""

    @abstractmethod
    def _evaluate(self, xbar: FloatArray, memory: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Unchecked evaluation: ``xbar`` has shape ``(n̄,)`` and is finite."""

    def law_arrays(self) -> LawArrays:
        """The law as :class:`LawArrays`, for the compiled simulation back-end.

        Raises
        ------
        ParameterError
            For a law that is not a variable-gain law (this default): simulate it with
            ``backend="numpy"``.
        """
        raise ParameterError(
            f"{type(self).__name__} has no array form; simulate it with backend='numpy'")

    def theta_hat(self, memory: FloatArray) -> FloatArray:
        """The parameter estimate ``θ̂`` stored in ``memory``, shape ``(n_params,)``.

        The default is the memory itself, which is right for both laws of this package.
        """
        return memory

    def __call__(self, xbar: ArrayLike, memory: ArrayLike) -> tuple[FloatArray, FloatArray]:
        """Evaluate the law.

        Parameters
        ----------
        xbar : array_like, shape (n̄,)
            Augmented state ``[∫e; x]`` (plant state as a deviation from trim).
        memory : array_like
            The memory returned by the previous call, or :meth:`initial_memory`.

        Returns
        -------
        u : ndarray, shape (m,)
            The input (deviation from the trim input).
        memory : ndarray
            The memory to pass to the next call.

        Raises
        ------
        DimensionError, NonFiniteError
            If ``xbar`` or ``memory`` has the wrong size or holds NaN/inf.
        """
        xb = as_vector(xbar, "xbar", self.n_states)
        mem = as_vector(memory, "memory", int(self.initial_memory().shape[0]))
        return self._evaluate(xb, mem)
