r"""One chunk of a campaign: draw its runs, fly every controller, summarise.

A chunk is the unit of work sent to a Dask worker, of atomic output and of resumption.
:func:`compute_chunk` is a pure function of ``(spec, design, chunk)``: run ``i`` draws its
signals from ``(seed, i)`` only, so the results do not depend on the chunk size, the
worker, or the order in which chunks finish.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..simulation import Scenario, SimulationStatus, simulate_batch
from ..simulation.batch import pinned_backend
from ..simulation.engine import time_grid
from ..simulation.signals import DrawnSignal
from .controllers import build_law
from .design import CampaignDesign
from .families import SignalContext, draw_run_signals
from .spec import CampaignSpec

__all__ = [
    "METRIC_NAMES",
    "ChunkResult",
    "compute_chunk",
    "run_scenario",
    "signal_context",
]

#: Per-run metrics (those of :class:`~adaptive_hinf.simulation.TrackingMetrics`, plus the
#: two L2 norms of the gain and the largest normalised radius of ``θ(t)``).
METRIC_NAMES = ("ise", "iae", "overshoot_percent", "settling_time", "steady_state_error",
                "peak_input", "rms_input", "l2_gain", "z_l2", "w_l2", "theta_radius_max")

#: The unit of each metric (the report's tables print them): ``y`` is the unit of the
#: tracked output, ``u`` of the input, ``z`` and ``ω`` of the performance output and of
#: ``ω_a = [r_d; ω]``, as the plant defines them; ``–`` a ratio (an L2 gain, or ``‖θ‖``
#: in the ellipsoid's own scale, 1 on its boundary).
METRIC_UNITS = {"ise": "y²·s", "iae": "y·s", "overshoot_percent": "%", "settling_time": "s",
                "steady_state_error": "y", "peak_input": "u", "rms_input": "u",
                "l2_gain": "–", "z_l2": "z·√s", "w_l2": "ω·√s", "theta_radius_max": "–"}


@dataclass(frozen=True, eq=False)
class ChunkResult:
    """What one chunk produces.

    Attributes
    ----------
    chunk : int
    columns : dict of str to ndarray
        The metrics table, one row per (run, controller), ordered by run then controller.
    trajectories : dict of str to ndarray
        Downsampled trajectories: ``t`` (T,), ``run_index`` (R,), ``controllers`` (C,),
        ``x`` (C, R, T, n), ``u`` (C, R, T, m), ``theta_hat`` (C, R, T, N), ``theta``
        (R, T, N), ``reference`` (R, T, p), ``disturbance`` (R, T, l), float32.
    """

    chunk: int
    columns: dict[str, np.ndarray]
    trajectories: dict[str, np.ndarray]


def signal_context(spec: CampaignSpec, design: CampaignDesign) -> SignalContext:
    """The :class:`SignalContext` of a campaign."""
    return SignalContext(spec.t_final, np.array(design.ellipsoid.sigma),
                         design.system.n_disturbances, design.system.n_outputs)


def run_scenario(spec: CampaignSpec, design: CampaignDesign, run_index: int) -> Scenario:
    """Run ``run_index`` as a :class:`~adaptive_hinf.simulation.Scenario` for ``simulate``."""
    draw = draw_run_signals(spec.theta, spec.disturbance, spec.reference,
                            signal_context(spec, design), seed=spec.seed, run_index=run_index)
    return _scenario(spec, design, draw, f"{spec.name} run {run_index}")


def _downsample(arr: np.ndarray, last: np.ndarray, stride: int, idx: np.ndarray) -> np.ndarray:
    """Records at the grid indices ``idx`` as float32, NaN after each run's last sample."""
    out = arr[:, idx // stride].astype(np.float32)
    out[idx[None, :] > last[:, None]] = np.nan
    return out


def _scenario(spec: CampaignSpec, design: CampaignDesign,
              draw: tuple[DrawnSignal, DrawnSignal, DrawnSignal], name: str) -> Scenario:
    th, w, r = draw
    return Scenario(spec.t_final, r.as_signal(), disturbance=w.as_signal(),
                    theta=th.as_signal(), x0=np.zeros(design.system.n_states),
                    weights=design.weights, ellipsoid=design.ellipsoid, name=name)


def compute_chunk(spec: CampaignSpec, design: CampaignDesign, chunk: int) -> ChunkResult:
    """Simulate chunk ``chunk`` of ``spec`` with every controller.

    All controllers fly all runs of the chunk in one call of
    :func:`~adaptive_hinf.simulation.simulate_batch` (the compiled back-end when numba is
    installed, whatever its cache holds: :func:`~adaptive_hinf.simulation.batch.pinned_backend`;
    the signals are sampled once for all of them); a run's row does not depend
    on the chunk it is in. The ``status`` column is ``"success"``, ``"diverged"`` (the
    closed loop left the divergence bound with a step the integrator is stable with:
    ``l2_gain = inf``) or ``"numerically_unstable"``
    (the step-size check had flagged ``dt``: the run says nothing about the certificate,
    its ``l2_gain`` is NaN and it is never counted as a violation).

    Returns
    -------
    ChunkResult
    """
    runs = list(spec.chunk_runs(chunk))
    ctx = signal_context(spec, design)
    draws = [draw_run_signals(spec.theta, spec.disturbance, spec.reference, ctx,
                              seed=spec.seed, run_index=i) for i in runs]
    scenarios_in = [_scenario(spec, design, d, f"{spec.name} run {i}")
                    for d, i in zip(draws, runs, strict=True)]
    p, n = design.system.n_outputs, design.system.n_states
    f32 = np.float32
    scenarios = [json.dumps({"theta": th.params(), "disturbance": wd.params(),
                             "reference": rd.params()}, sort_keys=True)
                 for th, wd, rd in draws]
    met_by_ctrl: list[dict[str, np.ndarray]] = []
    status_by_ctrl: list[list[str]] = []
    down_by_ctrl: list[dict[str, np.ndarray]] = []
    shared: dict[str, np.ndarray] = {}
    n_steps = len(time_grid(spec.t_final, spec.dt).t) - 1
    idx = np.unique(np.round(np.linspace(0, n_steps, spec.trajectory_samples)).astype(int))
    steps = np.diff(idx)
    stride = int(steps[0]) if steps.size and np.all(steps == steps[0]) else 1
    flown = simulate_batch(  # type: ignore[call-overload]
        design.system, [build_law(design, c) for c in spec.controllers], scenarios_in,
        dt=spec.dt, method=spec.method, record_every=stride, step_check="warn",
        backend=pinned_backend(), **spec.simulation_options())
    for bt in flown:
        met = {name: np.asarray(getattr(bt.metrics, name), dtype=np.float64).copy()
               for name in METRIC_NAMES if name != "theta_radius_max"}
        met["theta_radius_max"] = np.asarray(bt.theta_radius_max, dtype=np.float64)
        diverged = np.array([s is SimulationStatus.DIVERGED for s in bt.status])
        met["l2_gain"][diverged] = np.inf
        met_by_ctrl.append(met)
        status_by_ctrl.append([s.value for s in bt.status])
        down_by_ctrl.append({"x": _downsample(bt.xbar[:, :, p:p + n], bt.last, stride, idx),
                             "u": _downsample(bt.u, bt.last, stride, idx),
                             "theta_hat": _downsample(bt.theta_hat, bt.last, stride, idx)})
        if not shared:
            shared = {k: getattr(bt, k)[:, idx // stride].astype(f32)
                      for k in ("theta", "reference", "disturbance")}
        t = bt.t[idx // stride]
    del flown
    cols: dict[str, list[Any]] = {k: [] for k in ("run_index", "controller", "chunk",
                                                   "status", *METRIC_NAMES, "theta_family",
                                                   "disturbance_family", "reference_family",
                                                   "scenario")}
    for r_pos, run in enumerate(runs):
        th_draw, w_draw, r_draw = draws[r_pos]
        for c_pos, ctrl in enumerate(spec.controllers):
            met = met_by_ctrl[c_pos]
            cols["run_index"].append(run)
            cols["controller"].append(ctrl.name)
            cols["chunk"].append(chunk)
            cols["status"].append(status_by_ctrl[c_pos][r_pos])
            for name in METRIC_NAMES:
                cols[name].append(float(met[name][r_pos]))
            cols["theta_family"].append(th_draw.family)
            cols["disturbance_family"].append(w_draw.family)
            cols["reference_family"].append(r_draw.family)
            cols["scenario"].append(scenarios[r_pos])
    columns = {
        "run_index": np.asarray(cols["run_index"], dtype=np.int64),
        "controller": np.asarray(cols["controller"], dtype=object),
        "chunk": np.asarray(cols["chunk"], dtype=np.int32),
        "status": np.asarray(cols["status"], dtype=object),
        **{k: np.asarray(cols[k], dtype=np.float64) for k in METRIC_NAMES},
        **{k: np.asarray(cols[k], dtype=object) for k in ("theta_family", "disturbance_family",
                                                          "reference_family", "scenario")},
    }
    traj = {
        "t": t,
        "run_index": np.asarray(runs, dtype=np.int64),
        "controllers": np.asarray([c.name for c in spec.controllers]),
        **{k: np.stack([d[k] for d in down_by_ctrl]) for k in ("x", "u", "theta_hat")},
        **shared,
    }
    assert traj["x"].shape[0] == len(spec.controllers)
    return ChunkResult(chunk=chunk, columns=columns, trajectories=traj)
