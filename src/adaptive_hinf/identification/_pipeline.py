"""From a log file to an identified set, its validation and the uncertain plant, in one call.

:class:`LogIdentificationSpec` says everything the chain needs (signals, grid, segment
selection, model, noise bound, method, plant); it is built in Python, from the TOML file
of ``adaptive-hinf identify --model`` (:meth:`LogIdentificationSpec.from_toml`), or from
command-line options. :func:`identify_from_log` runs ``read → resample → select →
split → identify_model → validate_prediction → identified_plant`` and returns every
intermediate result with what each step dropped.

A TOML file::

    [data]
    signals = { r = "vehicle_angular_velocity.xyz[2]",
                u = "vehicle_torque_setpoint.xyz[2]|actuator_controls_0.control[2]",
                armed = "vehicle_status.arming_state" }
    dt = 0.005          # resampling grid (s); required for ULog
    hold = ["u", "armed"]
    flag = "armed"      # keep the samples where armed == 2
    flag_value = 2
    holdout = 0.3       # last 30 % of the time held out for validation

    [model]
    output = "r"
    terms = ["r[k-1]", "u[k-2]", "1"]
    names = ["a", "b", "c"]

    [identify]
    method = "volume"
    gamma_factor = 1.2

    [plant]
    states = ["r"]
    inputs = ["u"]
    uncertain = ["a", "b"]
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .._exceptions import ParameterError
from ._holdout import PredictionCheck, validate_prediction
from ._logs import (
    LogSignals,
    Segments,
    read_dataflash,
    read_table,
    read_tlog,
    read_ulog,
    resample,
    select_segments,
)
from ._model_identification import IdentificationMethod, ModelIdentification, identify_model
from ._plant import IdentifiedPlant, identified_plant
from ._regression_model import RegressionModel

__all__ = ["LogIdentification", "LogIdentificationSpec", "identify_from_log"]

_ULOG_SUFFIXES = (".ulg", ".ulog")
#: Largest model TOML read (bytes): a model file is a few dozen lines.
MAX_MODEL_BYTES = 2**20


@dataclass(frozen=True)
class LogIdentificationSpec:
    """Everything :func:`identify_from_log` needs (see the module doc for the TOML form).

    Attributes
    ----------
    model : RegressionModel
    signals : dict of str to str
        Signal name to a ULog ``topic.field`` or a table column (default: the column of the
        same name).
    time : str
        Time column of a table.
    time_scale : float
        Table time to seconds.
    dt : float or None
        Resampling step; required for ULog, optional for tables (which are then taken as
        they are: one segment, rows in order).
    max_gap : float or None
    hold : tuple of str
    window : (float, float) or None
    flag, flag_value : str, float or None
    drop_nan : bool
    holdout : float
        Fraction of the time at the end held out for validation (0: none).
    method : str
    gamma, gamma_factor : float
    states, inputs, uncertain : tuple of str
        For the plant (empty ``states``: no plant).
    kinematics : dict of str to str
    armed_signal : str, armed_value : float
        A selected sample with ``armed_signal != armed_value`` makes a warning.
    """

    model: RegressionModel
    signals: dict[str, str] = field(default_factory=dict)
    time: str = "t"
    time_scale: float = 1.0
    dt: float | None = None
    max_gap: float | None = None
    hold: tuple[str, ...] = ()
    window: tuple[float, float] | None = None
    flag: str | None = None
    flag_value: float | None = None
    drop_nan: bool = False
    holdout: float = 0.0
    method: IdentificationMethod = "volume"
    gamma: float | None = None
    gamma_factor: float = 1.2
    states: tuple[str, ...] = ()
    inputs: tuple[str, ...] = ()
    uncertain: tuple[str, ...] | None = None
    kinematics: dict[str, str] = field(default_factory=dict)
    armed_signal: str = "armed"
    armed_value: float = 2.0

    def __post_init__(self) -> None:
        if not 0.0 <= self.holdout < 1.0:
            raise ParameterError(f"holdout must be in [0, 1); got {self.holdout}")

    @classmethod
    def from_toml(cls, path: str | Path, **overrides: Any) -> LogIdentificationSpec:
        """Read a TOML file (tables ``[data]``, ``[model]``, ``[identify]``, ``[plant]``);
        ``overrides`` (non-``None`` values) replace its entries.

        Raises
        ------
        FileNotFoundError, IsADirectoryError, PermissionError
            From opening it.
        UnicodeDecodeError
            If it is not UTF-8.
        ParameterError
            Not a regular file (a FIFO, a device: refused without blocking) or larger than
            ``MAX_MODEL_BYTES`` (1 MiB), before it is read; bad TOML (line named), an unknown
            table or key, a missing ``[model]``.
        """
        from .._input_files import read_input_bytes

        p = Path(path)
        text = read_input_bytes(p, "model TOML", limit=MAX_MODEL_BYTES).decode("utf-8")
        try:
            doc = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise ParameterError(f"{p}: {err}") from err
        unknown = set(doc) - {"data", "model", "identify", "plant"}
        if unknown:
            raise ParameterError(f"{p}: unknown table(s) {sorted(unknown)}; known: data, "
                                 "model, identify, plant")
        if "model" not in doc:
            raise ParameterError(f"{p}: no [model] table (output, terms)")
        try:
            model = RegressionModel.from_dict(doc["model"])
        except ParameterError as err:
            raise ParameterError(f"{p}: {err}") from err
        flat: dict[str, Any] = {}
        for table in ("data", "identify", "plant"):
            flat.update(doc.get(table, {}))
        return cls.from_options(model, {**flat, **{k: v for k, v in overrides.items()
                                                    if v is not None}}, where=str(p))

    @classmethod
    def from_options(cls, model: RegressionModel, options: Mapping[str, Any], *,
                     where: str = "options") -> LogIdentificationSpec:
        """From a flat mapping of the attribute names (unknown keys are an error)."""
        names = {f.name for f in fields(cls)} - {"model"}
        unknown = set(options) - names
        if unknown:
            raise ParameterError(f"{where}: unknown key(s) {sorted(unknown)}; known: "
                                 f"{sorted(names)}")
        kw = dict(options)
        for key in ("hold", "states", "inputs"):
            if key in kw:
                kw[key] = tuple(kw[key])
        if kw.get("uncertain") is not None:
            kw["uncertain"] = tuple(kw["uncertain"])
        if kw.get("window") is not None:
            w = tuple(float(x) for x in kw["window"])
            if len(w) != 2 or not w[1] > w[0]:
                raise ParameterError(f"{where}: window must be [t0, t1] with t1 > t0")
            kw["window"] = w
        return replace(cls(model), **kw)


@dataclass(frozen=True, eq=False)
class LogIdentification:
    """Every result of the chain, and what each step reported.

    Attributes
    ----------
    spec : LogIdentificationSpec
    log : LogSignals
    estimation, validation : Segments or None
    identification : ModelIdentification
    check : PredictionCheck or None
        On the held-out segment (``None`` without one).
    plant : IdentifiedPlant or None
    report : tuple of str
    warnings : tuple of str
    """

    spec: LogIdentificationSpec
    log: LogSignals
    estimation: Segments
    validation: Segments | None
    identification: ModelIdentification
    check: PredictionCheck | None
    plant: IdentifiedPlant | None
    report: tuple[str, ...]
    warnings: tuple[str, ...]

    def as_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {"source": self.log.source, "steps": list(self.report),
                "identification": self.identification.as_dict(),
                "validation": None if self.check is None else self.check.as_dict(),
                "plant": None if self.plant is None else self.plant.as_dict(),
                "warnings": list(self.warnings)}


def _as_segments(log: LogSignals) -> Segments:
    """A table taken as it is: its rows, one segment."""
    t = next(iter(log.signals.values()))[0]
    seg = {"t": t, **{name: v for name, (_, v) in log.signals.items()}}
    step = float(np.median(np.diff(t))) if t.size > 1 else float("nan")
    return Segments([seg], step, (*log.report, f"taken as sampled ({t.size} rows, median "
                                               f"step {step:.6g} s; no resampling)"))


def identify_from_log(path: str | Path, spec: LogIdentificationSpec) -> LogIdentification:
    """Run the chain of the module doc on the file at ``path``.

    Raises
    ------
    ParameterError, NonFiniteError, DimensionError
        Bad input at any step, named in one line (nothing is written here).
    """
    p = Path(path)
    model = spec.model
    wanted = {s: spec.signals.get(s, s) for s in model.signals}
    for extra in (*spec.hold, spec.flag, spec.armed_signal):
        if extra and extra in spec.signals and extra not in wanted:
            wanted[extra] = spec.signals[extra]
    suffix = p.suffix.lower()
    is_ulog = suffix in (*_ULOG_SUFFIXES, ".bin", ".tlog")  # a flight log: resample it
    if suffix == ".bin":
        log = read_dataflash(p, wanted)
    elif suffix == ".tlog":
        log = read_tlog(p, wanted)
    elif is_ulog:
        log = read_ulog(p, wanted)
    else:
        log = read_table(p, wanted, time=spec.time, time_scale=spec.time_scale,
                         drop_nonfinite=spec.drop_nan)
    if spec.dt is not None:
        seg = resample(log, spec.dt, max_gap=spec.max_gap,
                       hold=[h for h in spec.hold if h in log.signals])
    elif is_ulog:
        raise ParameterError("a flight log needs a resampling step dt (its messages have "
                             "their own, irregular time stamps): give --dt")
    else:
        seg = _as_segments(log)
    warnings: list[str] = []
    if spec.dt is None and seg.segments[0]["t"].size > 2:
        steps = np.diff(seg.segments[0]["t"])
        if float(np.max(steps)) > 1.5 * float(np.min(steps)):
            warnings.append(f"the time steps vary from {np.min(steps):.4g} s to "
                            f"{np.max(steps):.4g} s but the rows are taken as sampled: lags "
                            "and delays count rows, not seconds. Resample with dt (--dt)")
    if spec.window is not None or spec.flag is not None:
        seg = select_segments(seg, window=spec.window, flag=spec.flag,
                              flag_value=spec.flag_value)
    if spec.armed_signal in log.signals:
        off = sum(int(np.count_nonzero(s[spec.armed_signal] != spec.armed_value))
                  for s in seg.segments)
        if off:
            warnings.append(f"{off} of {seg.n_samples} selected samples were recorded with "
                            f"{spec.armed_signal} != {spec.armed_value:g} (disarmed: motors "
                            "off); an input gain identified there is not a control "
                            "effectiveness. Select the armed samples (flag)")
    validation: Segments | None = None
    if spec.holdout > 0:
        est, validation = seg.split(1.0 - spec.holdout)
    else:
        est = seg
    ident = identify_model(model, est.segments, method=spec.method, gamma=spec.gamma,
                           gamma_factor=spec.gamma_factor)
    warnings.extend(ident.warnings)
    check = None
    if validation is not None and validation.segments and ident.shape is not None:
        check = validate_prediction(ident, model.build(validation.segments))
    plant = None
    if spec.states and ident.shape is not None:
        plant = identified_plant(ident, states=spec.states, inputs=spec.inputs,
                                 dt=spec.dt, uncertain=spec.uncertain,
                                 kinematics=spec.kinematics)
        if plant.dropped_delay > 0:
            warnings.append(f"the plant drops the input delay of {plant.dropped_delay:.4g} s "
                            "(the synthesis has no delay); check its effect on the design")
    report = [*est.report, f"estimation: {ident.regression.n_samples} rows "
              f"({ident.regression.dropped} consumed by lags)"]
    if check is not None:
        report.append(f"validation: {check.n_samples} held-out rows")
    return LogIdentification(spec=spec, log=log, estimation=est, validation=validation,
                             identification=ident, check=check, plant=plant,
                             report=tuple(report), warnings=tuple(dict.fromkeys(warnings)))
