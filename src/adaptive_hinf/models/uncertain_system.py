"""Linear systems with affine dependence on an uncertain parameter vector (paper eq 7)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, ParameterError
from .._validation import FloatArray, as_matrix, as_matrix_stack, as_vector

__all__ = ["UncertainAffineSystem"]


def _stack(value: Any, name: str, count: int, shape: tuple[int, int]) -> FloatArray:
    if value is None:
        return np.zeros((count, *shape))
    return as_matrix_stack(value, name, count, shape)


def _state_space_parts(system: Any) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray,
                                              dict[str, tuple[str, ...]]]:
    """``(A, B, C, D, names)`` of a python-control or SciPy continuous-time LTI system."""
    module = type(system).__module__.split(".")[0]
    if module == "control" and not hasattr(system, "A"):  # a TransferFunction, say
        from .._optional import require_control

        try:
            system = require_control("UncertainAffineSystem.from_statespace").ss(system)
        except (TypeError, ValueError) as err:  # a NonlinearIOSystem, say
            raise ParameterError(
                f"nominal must be a linear time-invariant system; got {type(system).__name__} "
                f"({err}); linearise it first (control.linearize(sys, xeq, ueq))") from None
    elif module == "scipy" and not hasattr(system, "A") and hasattr(system, "to_ss"):
        system = system.to_ss()  # scipy.signal.lti / TransferFunction / ZerosPolesGain
    if not all(hasattr(system, k) for k in "ABCD"):
        raise ParameterError(
            "nominal must be a python-control StateSpace (or TransferFunction) or a SciPy "
            f"StateSpace/lti; got {type(system).__name__}")
    dt = getattr(system, "dt", None)
    if dt not in (None, 0):
        raise ParameterError(
            f"nominal must be a continuous-time system (dt = 0 or None); got dt = {dt!r}; "
            "the design of Theorem 1 is in continuous time: convert with d2c first")
    names: dict[str, tuple[str, ...]] = {}
    for attr, key in (("state_labels", "state_names"), ("input_labels", "input_names"),
                      ("output_labels", "output_names")):
        labels = getattr(system, attr, None)
        if labels:
            names[key] = tuple(str(x) for x in labels)
    return (as_matrix(system.A, "nominal.A"), as_matrix(system.B, "nominal.B"),
            as_matrix(system.C, "nominal.C"), as_matrix(system.D, "nominal.D"), names)


def _direction(
    item: Any, index: int, n: int, m: int, l: int
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """One perturbation direction ``(A_i, B_i, B_ωi)`` from a mapping or a tuple."""
    if isinstance(item, Mapping):
        unknown = set(item) - {"A", "B", "Bw"}
        if unknown:
            raise ParameterError(
                f"directions[{index}] has unknown keys {sorted(unknown)}; use 'A', 'B', 'Bw'")
        parts = [item.get("A"), item.get("B"), item.get("Bw")]
    elif isinstance(item, Sequence) and not isinstance(item, str) and 1 <= len(item) <= 3:
        parts = [*item, None, None][:3]
    else:
        raise ParameterError(
            f"directions[{index}] must be a tuple (A_i, B_i, Bw_i) (trailing entries may be "
            f"omitted, None means zero) or a mapping with keys 'A', 'B', 'Bw'; got {item!r}")
    shapes = ((n, n), (n, m), (n, l))
    out = []
    for key, part, shape in zip(("A", "B", "Bw"), parts, shapes, strict=True):
        out.append(np.zeros(shape) if part is None
                   else as_matrix(part, f"directions[{index}][{key!r}]", shape))
    return out[0], out[1], out[2]


@dataclass(frozen=True, eq=False)
class UncertainAffineSystem:
    r"""Uncertain linear plant ``x' = A(θ)x + B(θ)u + B_ω(θ)ω``, ``y = C1 x`` (eq 7).

    ``A(θ) = A0 + Σ_i θ_i A_i`` and likewise ``B(θ)``, ``B_ω(θ)``.

    Parameters
    ----------
    A0 : array_like, shape (n, n)
    A : sequence of array_like, shape (N, n, n)
        The directions ``A_1..A_N``; ``N`` is the number of uncertain parameters.
    B0 : array_like, shape (n, m)
    B : sequence of array_like, shape (N, n, m), optional
        Zero if omitted.
    Bw0 : array_like, shape (n, l)
    Bw : sequence of array_like, shape (N, n, l), optional
        Zero if omitted.
    C1 : array_like, shape (p, n)
        Measured (tracked) output.
    state_names, input_names, output_names, parameter_names : tuple of str, optional
        Labels used in reports.

    Examples
    --------
    >>> import numpy as np
    >>> sys = UncertainAffineSystem(
    ...     A0=[[0, 1], [-3.33, -1.38]], A=[[[0, 0], [-3.33, 0]]],
    ...     B0=[[0], [72.32]], Bw0=[[0], [1]], C1=[[1, 0]])
    >>> sys.n_states, sys.n_inputs, sys.n_params
    (2, 1, 1)
    >>> float(sys.at([0.5])[0][1, 0])
    -4.995
    """

    A0: FloatArray
    A: FloatArray
    B0: FloatArray
    Bw0: FloatArray
    C1: FloatArray
    B: FloatArray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    Bw: FloatArray = field(default_factory=lambda: np.zeros((0, 0, 0)))
    state_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    output_names: tuple[str, ...] = ()
    parameter_names: tuple[str, ...] = ()

    def __init__(
        self,
        A0: ArrayLike,
        A: Any,
        B0: ArrayLike,
        Bw0: ArrayLike,
        C1: ArrayLike,
        B: Any = None,
        Bw: Any = None,
        *,
        state_names: tuple[str, ...] | list[str] = (),
        input_names: tuple[str, ...] | list[str] = (),
        output_names: tuple[str, ...] | list[str] = (),
        parameter_names: tuple[str, ...] | list[str] = (),
    ) -> None:
        a0 = as_matrix(A0, "A0")
        n = a0.shape[0]
        if a0.shape != (n, n):
            raise DimensionError(f"A0 must be square; got shape {a0.shape}")
        b0 = as_matrix(B0, "B0", (n, None))
        m = b0.shape[1]
        bw0 = as_matrix(Bw0, "Bw0", (n, None))
        c1 = as_matrix(C1, "C1", (None, n))
        a = as_matrix_stack(A, "A", None, (n, n))
        big_n = a.shape[0]
        b = _stack(B, "B", big_n, (n, m))
        bw = _stack(Bw, "Bw", big_n, (n, bw0.shape[1]))
        for attr, value in (("A0", a0), ("A", a), ("B0", b0), ("B", b), ("Bw0", bw0),
                            ("Bw", bw), ("C1", c1)):
            value.setflags(write=False)
            object.__setattr__(self, attr, value)
        names = {
            "state_names": (tuple(state_names), n),
            "input_names": (tuple(input_names), m),
            "output_names": (tuple(output_names), c1.shape[0]),
            "parameter_names": (tuple(parameter_names), big_n),
        }
        for attr, (labels, size) in names.items():
            if labels and len(labels) != size:
                raise DimensionError(f"{attr} must have {size} entries; got {len(labels)}")
            object.__setattr__(self, attr, labels)

    # ------------------------------------------------------------------ constructors
    @classmethod
    def from_statespace(
        cls,
        nominal: Any,
        directions: Sequence[Any] = (),
        *,
        n_controls: int | None = None,
        parameter_names: Sequence[str] = (),
    ) -> UncertainAffineSystem:
        r"""Build the uncertain plant of eq (7) from a nominal state-space model.

        Parameters
        ----------
        nominal : control.StateSpace, control.TransferFunction or scipy.signal.lti
            The nominal plant ``θ = 0`` (a SciPy ``StateSpace`` is an ``lti`` too),
            continuous time, ``D = 0``. Its inputs are
            ``[u; ω]``: the first ``n_controls`` columns of ``B`` are the control inputs
            (``B0``), the remaining ones the exogenous inputs (``B_ω0``). Its outputs are the
            tracked outputs ``y = C1 x``. python-control's state, input and output labels
            are kept as ``state_names``, ``input_names`` (of ``u``) and ``output_names``;
            SciPy systems carry none.
        directions : sequence of length N
            One entry per uncertain parameter ``θ_i``: the perturbation matrices
            ``(A_i, B_i, B_ωi)`` of ``A(θ) = A0 + Σ θ_i A_i``, ``B(θ) = B0 + Σ θ_i B_i``,
            ``B_ω(θ) = B_ω0 + Σ θ_i B_ωi``, with shapes ``(n, n)``, ``(n, m)``, ``(n, l)``
            (``m`` control inputs, ``l`` exogenous inputs). Give a tuple (trailing entries
            may be omitted; ``None`` is zero) or a mapping with keys ``"A"``, ``"B"``,
            ``"Bw"`` (missing keys are zero). Empty: a certain plant (``N = 0``).
        n_controls : int, optional
            Number ``m`` of control inputs among the nominal's inputs. Default: all of
            them, and then the disturbance enters where the control does
            (``B_ω0 = B0``, an input disturbance with certain ``B_ω``, ``l = m``).
        parameter_names : sequence of str, optional
            Names of ``θ_1..θ_N`` (length ``N``).

        Returns
        -------
        UncertainAffineSystem

        Raises
        ------
        ParameterError
            For a discrete-time or non-LTI ``nominal``, a nonzero ``D`` or a bad direction.
        DimensionError
            For a direction of the wrong shape.

        Notes
        -----
        Only a python-control *TransferFunction* needs python-control (it is converted with
        ``control.ss``); state-space objects of either library are read through their
        ``A, B, C, D`` attributes. The reverse direction is
        :meth:`~adaptive_hinf.synthesis.VariableGainDesign.closed_loop`.

        Examples
        --------
        >>> import control
        >>> G = control.ss([[0, 1], [-2.0, -0.5]], [[0, 0], [1.0, 1.0]], [[1, 0]], 0,
        ...                inputs=["force", "gust"], outputs=["pos"], states=["q", "v"])
        >>> plant = UncertainAffineSystem.from_statespace(
        ...     G, [([[0, 0], [-2.0, 0]],), {"B": [[0], [1.0]]}], n_controls=1,
        ...     parameter_names=["dstiffness", "dgain"])
        >>> plant.input_names, plant.output_names, plant.n_params, plant.n_disturbances
        (('force',), ('pos',), 2, 1)
        """
        a0, b_all, c1, d, labels = _state_space_parts(nominal)
        n, k = a0.shape[0], b_all.shape[1]
        if np.any(d != 0):
            raise ParameterError(
                "nominal must have D = 0 (the plant of eq 7 has no feed-through from u or ω "
                f"to y); got D = {d.tolist()}")
        m = k if n_controls is None else int(n_controls)
        if not 1 <= m <= k:
            raise ParameterError(f"n_controls must be in 1..{k} (the nominal's inputs); "
                                 f"got {n_controls}")
        b0 = b_all[:, :m]
        bw0 = b0.copy() if n_controls is None else b_all[:, m:]
        if bw0.shape[1] == 0:
            raise ParameterError(
                "the nominal has no exogenous input left after the first n_controls = "
                f"{m} inputs; give the disturbance columns, or omit n_controls for an input "
                "disturbance (B_ω = B0)")
        l = bw0.shape[1]
        dirs = [_direction(item, i, n, m, l) for i, item in enumerate(directions)]
        big_n = len(dirs)
        a = np.array([x[0] for x in dirs]).reshape(big_n, n, n)
        b = np.array([x[1] for x in dirs]).reshape(big_n, n, m)
        bw = np.array([x[2] for x in dirs]).reshape(big_n, n, l)
        inputs = labels.get("input_names", ())
        return cls(a0, a, b0, bw0, c1, b, bw,
                   state_names=labels.get("state_names", ()),
                   input_names=inputs[:m],
                   output_names=labels.get("output_names", ()),
                   parameter_names=tuple(parameter_names))

    # ------------------------------------------------------------------ dimensions
    @property
    def n_states(self) -> int:
        """Number of states ``n``."""
        return int(self.A0.shape[0])

    @property
    def n_inputs(self) -> int:
        """Number of control inputs ``m``."""
        return int(self.B0.shape[1])

    @property
    def n_disturbances(self) -> int:
        """Number of exogenous inputs ``l``."""
        return int(self.Bw0.shape[1])

    @property
    def n_outputs(self) -> int:
        """Number of measured outputs ``p``."""
        return int(self.C1.shape[0])

    @property
    def n_params(self) -> int:
        """Number of uncertain parameters ``N``."""
        return int(self.A.shape[0])

    # ------------------------------------------------------------------ evaluation
    def _theta(self, theta: ArrayLike) -> FloatArray:
        return as_vector(theta, "theta", self.n_params)

    def at(self, theta: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Frozen matrices ``(A(θ), B(θ), B_ω(θ))`` at one parameter value."""
        th = self._theta(theta)
        return (
            self.A0 + np.tensordot(th, self.A, axes=1),
            self.B0 + np.tensordot(th, self.B, axes=1),
            self.Bw0 + np.tensordot(th, self.Bw, axes=1),
        )

    def influential_parameters(self, *, atol: float = 0.0) -> dict[str, tuple[int, ...]]:
        """Indices of parameters that enter ``A``, ``B`` and ``B_ω`` (nonzero directions)."""

        def nz(stack: FloatArray) -> tuple[int, ...]:
            return tuple(i for i in range(stack.shape[0]) if np.max(np.abs(stack[i]), initial=0)
                         > atol)

        return {"A": nz(self.A), "B": nz(self.B), "Bw": nz(self.Bw)}

    def __repr__(self) -> str:
        return (
            f"UncertainAffineSystem(n={self.n_states}, m={self.n_inputs}, "
            f"l={self.n_disturbances}, p={self.n_outputs}, N={self.n_params})"
        )
