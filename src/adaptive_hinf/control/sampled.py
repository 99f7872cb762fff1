"""A discrete-time (sampled) implementation of a state-feedback tracking controller."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal, get_args

import numpy as np
from numpy.typing import ArrayLike

from .._exceptions import DimensionError, MeasurementError, ParameterError
from .._validation import FloatArray, as_matrix, as_positive_scalar, as_vector
from ..plants.actuator import ActuatorLimits
from .actuator_model import DeviationActuator
from .anti_windup import AntiWindup, compile_anti_windup
from .base import StateFeedbackLaw

__all__ = ["IntegralRule", "SampledController"]

#: Quadrature of the tracking-error integral between samples.
IntegralRule = Literal["forward_euler", "trapezoid"]
INTEGRAL_RULES: tuple[str, ...] = get_args(IntegralRule)


def check_integral_rule(value: object) -> IntegralRule:
    """Validate an integral-rule string once (``ParameterError`` if unknown)."""
    if value not in INTEGRAL_RULES:
        raise ParameterError(f"integral_rule must be one of {INTEGRAL_RULES}; got {value!r}")
    return value  # type: ignore[return-value]


def _check_envelope(value: ArrayLike | None, n: int) -> FloatArray | None:
    """Validate ``measurement_envelope``: positive, finite or ``inf``, shape ``(n,)``."""
    if value is None:
        return None
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(n, float(arr))
    if arr.shape != (n,):
        raise DimensionError(f"measurement_envelope must be a number or have shape ({n},); "
                             f"got shape {arr.shape}")
    if np.any(np.isnan(arr)) or np.any(arr <= 0):
        raise ParameterError(f"measurement_envelope must be positive (inf: unbounded); got "
                             f"{arr.tolist()}")
    arr.setflags(write=False)
    return arr


def _tracked_output(law: StateFeedbackLaw, C1: ArrayLike | None) -> FloatArray:
    """``C1`` of the controller: the law's (if it knows it), checked against a given one."""
    own = law.C1
    if C1 is None:
        if own is None:
            raise ParameterError(
                f"give C1 (the tracked output y = C1 x): this {type(law).__name__} does not "
                "know its plant (build it with from_design to carry the design's C1)")
        return own
    c1 = as_matrix(C1, "C1")
    if own is not None and (own.shape != c1.shape or not np.array_equal(own, c1)):
        raise ParameterError(
            "C1 disagrees with the law's own tracked output (the design's C1); leave C1 out "
            "to use the law's")
    return c1


class SampledController:
    r"""Real-time controller: the law on ``x̄ = [∫e; x - x_trim]`` at a fixed sample time.

    Each call of :meth:`step` takes the measured plant state ``x(t_k)`` and the reference
    ``r_d(t_k)``, forms the tracking error ``e_k = r_d(t_k) - C1 x(t_k)``, updates the
    integral ``ξ ≈ ∫e`` and the law's memory (``θ̂`` for the adaptive law), and returns the
    input ``u_k = u_trim + u_law`` to hold until the next sample.

    Parameters
    ----------
    law : StateFeedbackLaw
        E.g. :class:`AdaptiveLaw` or :class:`FixedGainLaw`.
    sample_time : float
        ``T_s > 0``.
    C1 : array_like, shape (p, n), optional
        Tracked output ``y = C1 x``; ``p + n`` must equal ``law.n_states``. Default: the
        law's own (:attr:`StateFeedbackLaw.C1`: an :class:`AdaptiveLaw` has it from its
        plant, a :class:`FixedGainLaw` from :meth:`~FixedGainLaw.from_design`); required
        when the law has none, and checked against the law's when both are given.
    x_trim : array_like, shape (n,), optional
        Trim state; the law sees ``x - x_trim``. Default zero.
    u_trim : array_like, shape (m,), optional
        Trim input added to the law's output. Default zero.
    integral_rule : {"forward_euler", "trapezoid"}, optional
        ``"forward_euler"``: ``ξ_k = T_s Σ_{j<k} e_j`` (the input at ``t_k`` uses the
        integral up to the previous sample; default). ``"trapezoid"``:
        ``ξ_k = ξ_{k-1} + T_s (e_{k-1} + e_k)/2`` with ``ξ_0 = 0``.
    actuator : ActuatorLimits, optional
        A model of the actuator (limits on the *absolute* input, like ``u_trim``). The
        controller tracks the input the actuator applies, :attr:`applied_input`: the
        command saturated into the limits and, with a finite ``rate``, moved from the
        previous applied value by at most ``rate·T_s`` per sample (a discrete slew-rate
        limiter, as :class:`~adaptive_hinf.plants.RateLimitedActuator`; the first sample
        applies the saturated command). :meth:`step` still returns the command. Default
        ``None``: no model, nothing changes.
    anti_windup : AntiWindup, optional
        Protection of ``ξ`` against windup (needs ``actuator``); see :class:`AntiWindup`
        for the discrete laws. Default ``None``.
    measurement_envelope : float or array_like, shape (n,), optional
        The physical envelope of the measurement: :meth:`step` refuses a sample with
        ``|x_i - x_trim_i| > measurement_envelope_i`` (a sensor glitch) with
        :class:`~adaptive_hinf.MeasurementError` and leaves the state untouched. Default
        ``None``: no envelope (non-finite measurements, and samples whose step would
        overflow, are refused all the same).
    integration : {"forward_euler", "trapezoid"}, optional
        Deprecated name of ``integral_rule`` (``DeprecationWarning``; removed in 0.3).

    Raises
    ------
    ParameterError
        For a bad option, ``anti_windup`` without ``actuator``, ``gain·T_s >= 2`` for
        back-calculation, or a law without the nominal gain ``K0`` that anti-windup
        needs.

    Notes
    -----
    *Guarantee.* The Theorem-1 certificate is for the continuous-time loop only; for this
    controller (``integral_rule="forward_euler"``, no actuator model) use
    :func:`~adaptive_hinf.synthesis.certify_sampled` at its ``sample_time`` (with the law's
    ``boundary_layer``), and :func:`~adaptive_hinf.synthesis.certify_max_sample_time` for the
    longest certified period (docs/deployment.md).

    :meth:`step` validates and only then calls :meth:`_step_impl`, which computes the new
    state in locals and commits it at the end: a rejected measurement leaves the
    controller unchanged. A measurement is rejected when it is not finite, when it is
    outside ``measurement_envelope``, and when any number of the step (the error, the
    integral, the command, the applied input, the law's memory) would not be finite: a
    finite but absurd sample such as ``x = (1e308, 1e308)`` cannot return NaN, nor leave
    a huge integral behind. :meth:`reset` returns to ``t = 0``.

    *Anti-windup in discrete time.* With ``u_cmd,k`` the command and ``v_k`` the applied
    input at sample ``k``, forward Euler updates
    ``ξ_{k+1} = ξ_k + Δ(T_s e_k; u_cmd,k, v_k)`` and the trapezoid rule
    ``ξ_k = ξ_{k-1} + Δ(T_s (e_{k-1} + e_k)/2; u_cmd,k-1, v_{k-1})``, where ``Δ`` is
    :meth:`IntegratorProtection.increment`: the excess of the last sample known when the
    update is made is fed back. This is the algebra of the ``"sampled"`` mode of
    :func:`~adaptive_hinf.simulation.simulate` with the same actuator and option.

    Examples
    --------
    >>> from adaptive_hinf.control import FixedGainLaw
    >>> ctrl = SampledController(FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01, C1=[[1.0, 0.0]])
    >>> ctrl.step([0.0, 0.0], [1.0])
    array([0.])
    >>> ctrl.step([0.0, 0.0], [1.0])  # the integral has grown by T_s * e = 0.01
    array([0.01])

    With a ±1 actuator and conditional integration, ``ξ`` stops growing once the command
    saturates:

    >>> from adaptive_hinf.control import AntiWindup
    >>> from adaptive_hinf.plants import ActuatorLimits
    >>> aw = SampledController(FixedGainLaw([[2.0, 0.0, 0.0]]), 0.1, C1=[[1.0, 0.0]],
    ...                        actuator=ActuatorLimits(-1.0, 1.0),
    ...                        anti_windup=AntiWindup("conditional"))
    >>> [float(aw.step([0.0, 0.0], [10.0])[0]) for _ in range(4)]
    [0.0, 2.0, 2.0, 2.0]
    >>> aw.applied_input, aw.saturated
    (array([1.]), True)
    """

    def __init__(
        self,
        law: StateFeedbackLaw,
        sample_time: float,
        *,
        C1: ArrayLike | None = None,
        x_trim: ArrayLike | None = None,
        u_trim: ArrayLike | None = None,
        integral_rule: IntegralRule = "forward_euler",
        actuator: ActuatorLimits | None = None,
        anti_windup: AntiWindup | None = None,
        measurement_envelope: ArrayLike | None = None,
        integration: IntegralRule | None = None,
    ) -> None:
        if not isinstance(law, StateFeedbackLaw):
            raise ParameterError(
                f"law must be a StateFeedbackLaw; got {type(law).__name__}")
        self._law = law
        self._ts = as_positive_scalar(sample_time, "sample_time")
        c1 = _tracked_output(law, C1)
        p, n = c1.shape
        if p + n != law.n_states:
            raise DimensionError(
                f"C1 has shape {c1.shape}, so x̄ = [∫e; x] has {p + n} entries; "
                f"the law expects n̄ = {law.n_states}")
        self._C1 = c1
        self._p, self._n, self._m = p, n, law.n_inputs
        self._x_trim = np.zeros(n) if x_trim is None else as_vector(x_trim, "x_trim", n)
        self._u_trim = (np.zeros(self._m) if u_trim is None
                        else as_vector(u_trim, "u_trim", self._m))
        if integration is not None:
            from .._deprecation import warn_renamed

            warn_renamed("SampledController(integration=...)", "integral_rule=")
            integral_rule = integration
        self._rule = check_integral_rule(integral_rule)
        self._actuator = (None if actuator is None
                          else DeviationActuator(actuator, self._u_trim))
        self._protection = compile_anti_windup(law, p, anti_windup, actuator=actuator,
                                               period=self._ts)
        self._envelope = _check_envelope(measurement_envelope, n)
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Return to ``t = 0``: zero integral, the law's initial memory."""
        self._integral = np.zeros(self._p)
        self._memory = self._law.initial_memory()
        self._last_integral = np.zeros(self._p)
        self._prev_error: FloatArray | None = None
        self._n_steps = 0
        # deviation command and applied input of the last sample (actuator model only)
        self._prev_cmd: FloatArray | None = None
        self._prev_applied: FloatArray | None = None

    @property
    def law(self) -> StateFeedbackLaw:
        """The feedback law."""
        return self._law

    @property
    def sample_time(self) -> float:
        """``T_s``."""
        return self._ts

    @property
    def C1(self) -> FloatArray:
        """The tracked-output matrix ``C1`` (a copy), shape ``(p, n)``."""
        return self._C1.copy()

    @property
    def x_trim(self) -> FloatArray:
        """The trim state the law's ``x - x_trim`` is taken about (a copy), shape ``(n,)``."""
        return self._x_trim.copy()

    @property
    def u_trim(self) -> FloatArray:
        """The trim input added to the law's output (a copy), shape ``(m,)``."""
        return self._u_trim.copy()

    @property
    def measurement_envelope(self) -> FloatArray | None:
        """The bound on ``|x - x_trim|`` per state (a copy), shape ``(n,)``, or ``None``."""
        return None if self._envelope is None else self._envelope.copy()

    @property
    def integral_rule(self) -> IntegralRule:
        """The quadrature rule of the error integral."""
        return self._rule

    @property
    def integration(self) -> IntegralRule:
        """Deprecated alias of :attr:`integral_rule` (removed in 0.3)."""
        from .._deprecation import warn_renamed

        warn_renamed("SampledController.integration", "SampledController.integral_rule")
        return self._rule

    @property
    def integral(self) -> FloatArray:
        """The integral ``ξ`` the law saw at the last :meth:`step` (a copy), shape ``(p,)``.

        Zero before the first step.
        """
        return self._last_integral.copy()

    @property
    def theta_hat(self) -> FloatArray:
        """The current estimate ``θ̂`` of the law (a copy), shape ``(law.n_params,)``."""
        return np.array(self._law.theta_hat(self._memory), dtype=np.float64)

    @property
    def actuator(self) -> ActuatorLimits | None:
        """The actuator model, or ``None``."""
        return None if self._actuator is None else self._actuator.limits

    @property
    def anti_windup(self) -> AntiWindup | None:
        """The anti-windup option, or ``None``."""
        return None if self._protection is None else self._protection.options

    @property
    def applied_input(self) -> FloatArray:
        """The input the modelled actuator applies after the last :meth:`step` (absolute).

        Equal to the returned command without an actuator model; ``u_trim`` before the
        first step.
        """
        if self._prev_applied is None:
            return self._u_trim.copy()
        return self._u_trim + self._prev_applied

    @property
    def saturated(self) -> bool:
        """Whether the applied input differed from the command at the last :meth:`step`."""
        if self._prev_applied is None or self._prev_cmd is None:
            return False
        return bool(np.any(self._prev_applied != self._prev_cmd))

    @property
    def n_steps(self) -> int:
        """Number of accepted samples since construction or :meth:`reset`."""
        return self._n_steps

    @property
    def time(self) -> float:
        """Time of the next sample, ``n_steps * T_s``."""
        return self._n_steps * self._ts

    # ------------------------------------------------------------------ interop
    def to_nlsys(
        self,
        *,
        measurement_names: Sequence[str] | None = None,
        reference_names: Sequence[str] | None = None,
        command_names: Sequence[str] | None = None,
        name: str = "sampled_controller",
    ) -> Any:
        r"""This controller as a discrete-time python-control ``NonlinearIOSystem``.

        The system has sample time ``dt = T_s``; its output is held between samples by
        whatever discrete plant it is connected to (``control.c2d(G, T_s, "zoh")`` is the
        zero-order hold of a real implementation). Connect it with ``control.interconnect``.

        Parameters
        ----------
        measurement_names : sequence of str, length n, optional
            Names of the measured plant state ``x(t_k)`` (inputs). Default ``x[i]``.
        reference_names : sequence of str, length p, optional
            Names of the reference ``r_d(t_k)`` (inputs). Default ``r[j]``.
        command_names : sequence of str, length m, optional
            Names of the held input ``u_k = u_trim + u_law`` (outputs). Default ``u[k]``.
        name : str, optional

        Returns
        -------
        control.NonlinearIOSystem
            Inputs ``[x; r_d]`` (``n + p``), outputs ``u`` (``m``), states
            ``[ξ (p); e_{k-1} (p); started (1); memory - memory_0]``: the error integral, the
            last error (used by the trapezoid rule), a flag set after the first sample and
            the law's memory (``θ̂`` for the adaptive law) relative to its initial value,
            so that the **zero state is the reset controller**. The output at sample ``k``
            is the value :meth:`step` returns; the update is the state :meth:`step` commits.

        Raises
        ------
        ParameterError
            With an actuator model (the saturation and slew limiter are not part of the
            exported system: model the actuator on the plant side), or a name list of the
            wrong length.
        ImportError
            Without python-control (``pip install 'adaptive-hinf[control]'``).

        Notes
        -----
        The system is built from the same law object (:meth:`StateFeedbackLaw._evaluate`)
        and the same quadrature as :meth:`step`; this object's own state is not used or
        changed.

        Examples
        --------
        >>> import control
        >>> from adaptive_hinf.control import FixedGainLaw
        >>> ctrl = SampledController(FixedGainLaw([[1.0, -2.0, -0.5]]), 0.01, C1=[[1.0, 0.0]])
        >>> sys = ctrl.to_nlsys()
        >>> sys.ninputs, sys.noutputs, sys.nstates, sys.dt
        (3, 1, 3, 0.01)
        """
        from .._optional import require_control

        ct = require_control("SampledController.to_nlsys")
        if self._actuator is not None:
            raise ParameterError(
                "to_nlsys exports the controller without its actuator model; build the "
                "SampledController without actuator= and model saturation on the plant side")
        n, p, m, ts = self._n, self._p, self._m, self._ts

        def labels(given: Sequence[str] | None, default: str, size: int, what: str
                   ) -> list[str]:
            if given is None:
                return [f"{default}[{i}]" for i in range(size)]
            out = [str(g) for g in given]
            if len(out) != size:
                raise ParameterError(f"{what} must have {size} entries; got {len(out)}")
            return out

        x_names = labels(measurement_names, "x", n, "measurement_names")
        r_names = labels(reference_names, "r", p, "reference_names")
        u_names = labels(command_names, "u", m, "command_names")
        law, c1, rule = self._law, self._C1, self._rule
        x_trim, u_trim = self._x_trim, self._u_trim
        memory0 = np.asarray(law.initial_memory(), dtype=np.float64)
        n_mem = memory0.shape[0]

        def evaluate(state: FloatArray, inputs: FloatArray
                     ) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
            integral, prev_e = state[:p], state[p:2 * p]
            started = state[2 * p] > 0.5
            memory = memory0 + state[2 * p + 1:]
            x, r = inputs[:n], inputs[n:]
            e = r - c1 @ x
            if rule == "forward_euler":
                xi = integral
                next_integral = xi + ts * e
            else:
                xi = integral + 0.5 * ts * (prev_e + e) if started else integral
                next_integral = xi
            u, new_memory = law._evaluate(np.concatenate([xi, x - x_trim]), memory)
            return u, new_memory, next_integral, e

        def update(t: float, state: Any, inputs: Any, params: Any) -> FloatArray:
            st = np.asarray(state, dtype=np.float64)
            _, new_memory, next_integral, e = evaluate(st, np.asarray(inputs, dtype=float))
            return np.concatenate([next_integral, e, [1.0], new_memory - memory0])

        def output(t: float, state: Any, inputs: Any, params: Any) -> FloatArray:
            u = evaluate(np.asarray(state, dtype=np.float64),
                         np.asarray(inputs, dtype=float))[0]
            return np.asarray(u_trim + u, dtype=np.float64)

        states = ([f"xi[{j}]" for j in range(p)] + [f"e_prev[{j}]" for j in range(p)]
                  + ["started"] + [f"memory[{i}]" for i in range(n_mem)])
        return ct.nlsys(update, output, inputs=x_names + r_names, outputs=u_names,
                        states=states, dt=ts, name=name)

    # ------------------------------------------------------------------ step
    def step(self, measurement_x: ArrayLike, reference: ArrayLike) -> FloatArray:
        """Process one sample and return the input to hold until the next one.

        Parameters
        ----------
        measurement_x : array_like, shape (n,)
            The measured plant state (absolute coordinates).
        reference : array_like, shape (p,)
            ``r_d(t_k)``.

        Returns
        -------
        ndarray, shape (m,)
            ``u_k = u_trim + u_law``.

        Raises
        ------
        DimensionError
            If a size is wrong (the message gives the expected and actual shape).
        NonFiniteError
            If the measurement or the reference holds NaN/inf; the state is unchanged.
        MeasurementError
            If the measurement is outside ``measurement_envelope``, or the step would
            produce a non-finite number (an absurd but finite sample); the state is
            unchanged.
        """
        x = as_vector(measurement_x, "measurement_x", self._n)
        r = as_vector(reference, "reference", self._p)
        if self._envelope is not None:
            with np.errstate(over="ignore", invalid="ignore"):
                outside = ~(np.abs(x - self._x_trim) <= self._envelope)
            if np.any(outside):
                i = int(np.argmax(outside))
                raise MeasurementError(
                    f"measurement_x[{i}] = {float(x[i])!r} is outside the envelope "
                    f"|x - x_trim| <= {float(self._envelope[i])!r}: refused, the "
                    "controller's state is unchanged", reason="envelope")
        return self._step_impl(x, r)

    def _refuse_overflow(self, *values: FloatArray) -> None:
        """Refuse a step in which a number would not be finite (before anything commits)."""
        # one test over all the step's numbers (a pass per array cost 13 µs of a 27 µs step)
        flat = np.concatenate([v if getattr(v, "ndim", 0) == 1 else np.ravel(v) for v in values])
        if not np.isfinite(flat).all():
            raise MeasurementError(
                "the step overflows on this measurement (a number of the step would be "
                "NaN or infinite): refused, the controller's state is unchanged; give the "
                "controller a measurement_envelope to refuse such samples by their size",
                reason="overflow")

    def _step_impl(self, x: FloatArray, r: FloatArray) -> FloatArray:
        with np.errstate(over="ignore", invalid="ignore"):  # refused below, not warned
            return self._step_checked(x, r)

    def _step_checked(self, x: FloatArray, r: FloatArray) -> FloatArray:
        if self._actuator is not None:
            return self._step_limited(x, r, self._actuator)
        e = r - self._C1 @ x
        if self._rule == "forward_euler":
            xi = self._integral
            next_integral = xi + self._ts * e
        else:
            prev = self._prev_error
            xi = self._integral if prev is None else self._integral + 0.5 * self._ts * (prev + e)
            next_integral = xi
        xbar = np.concatenate([xi, x - self._x_trim])
        u, memory = self._law._evaluate(xbar, self._memory)
        self._refuse_overflow(e, xbar, next_integral, u, np.asarray(memory))
        # commit
        self._last_integral = xi
        self._integral = next_integral
        self._prev_error = e
        self._memory = memory
        self._prev_cmd = self._prev_applied = u
        self._n_steps += 1
        return self._u_trim + u

    def _step_limited(self, x: FloatArray, r: FloatArray, act: DeviationActuator
                      ) -> FloatArray:
        # The same sequence with the actuator model and the protected integral update.
        ts, rule, prot = self._ts, self._rule, self._protection
        e = r - self._C1 @ x
        prev_e, prev_cmd, prev_app = self._prev_error, self._prev_cmd, self._prev_applied
        if rule == "forward_euler" or prev_e is None:
            xi = self._integral
        else:
            delta = 0.5 * ts * (prev_e + e)
            if prot is not None and prev_cmd is not None and prev_app is not None:
                delta = prot.increment(delta, prev_cmd, prev_app, ts)
            xi = self._integral + delta
        xbar = np.concatenate([xi, x - self._x_trim])
        u, memory = self._law._evaluate(xbar, self._memory)
        target = act.saturate(u)
        applied = target if prev_app is None else act.slew(prev_app, target, ts)
        if rule == "forward_euler":
            delta = ts * e
            next_integral = xi + (delta if prot is None
                                  else prot.increment(delta, u, applied, ts))
        else:
            next_integral = xi
        self._refuse_overflow(e, xbar, next_integral, u, applied, np.asarray(memory))
        # commit
        self._last_integral = xi
        self._integral = next_integral
        self._prev_error = e
        self._memory = memory
        self._prev_cmd, self._prev_applied = u, applied
        self._n_steps += 1
        return self._u_trim + u

