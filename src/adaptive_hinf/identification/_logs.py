"""Signals from logs as they come: CSV, Parquet, PX4 ULog; resampling, gaps and segments.

The chain is ``read_* → resample → select_segments → RegressionModel.build``. Each step
returns what it kept and a line saying what it dropped (:attr:`LogSignals.report`,
:attr:`Segments.report`).

* :func:`read_table` reads CSV or Parquet (by the file's suffix; Parquet needs pyarrow): a
  time column and named columns, all sharing the time stamps.
* :func:`read_ulog` reads PX4 ULog through the optional ``pyulog`` (``pip install
  adaptive-hinf[ulog]``): each signal is ``topic.field``, with alternatives separated by
  ``|`` for fields that moved between PX4 versions, and ``topic.q:yaw`` for the heading from
  a quaternion. Each signal keeps its own time stamps.
* :func:`read_dataflash` reads ArduPilot DataFlash ``.bin`` logs through the optional
  ``pymavlink`` (``pip install adaptive-hinf[ardupilot]``): ``MSG.Field`` signals
  (``RATE.Y``, ``RATE.YOut``, ``ATT.Yaw``, ``ARM.ArmState``; degrees).
* :func:`read_tlog` reads MAVLink telemetry logs (``.tlog``, what a ground station
  records) through pymavlink's ``mavutil``: ``MESSAGE.field`` signals of the vehicle's
  system, on the vehicle's clock.
* :func:`resample` puts the signals on one grid of step ``dt`` (linear interpolation, or the
  previous value for flags and setpoints) and splits it where a signal has a gap longer than
  ``max_gap``.
* :func:`select_segments` keeps a time window, and the samples where a flag holds (armed,
  not landed), in segments of a minimum length.

Common PX4 yaw fields (PX4 v1.12 to v1.15; see docs/identification.md): yaw rate
``vehicle_angular_velocity.xyz[2]`` (rad/s), yaw torque command
``vehicle_torque_setpoint.xyz[2]`` (v1.14 on) or ``actuator_controls_0.control[2]``
(before), heading ``vehicle_attitude.q:yaw``, armed ``vehicle_status.arming_state``
(2 = armed), landed ``vehicle_land_detected.landed``.
"""

from __future__ import annotations

import csv
import io
import math
import struct
from array import array
from collections import defaultdict
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from .._exceptions import NonFiniteError, ParameterError
from .._validation import FloatArray

__all__ = [
    "MAVLINK_YAW_FIELDS",
    "PX4_YAW_FIELDS",
    "LogSignals",
    "Segments",
    "read_table",
    "read_tlog",
    "read_ulog",
    "resample",
    "select_segments",
    "yaw_from_quaternion",
]

#: PX4 topic fields for a yaw-rate model (alternatives for older/newer PX4 after ``|``).
PX4_YAW_FIELDS: dict[str, str] = {
    "r": "vehicle_angular_velocity.xyz[2]",
    "u": "vehicle_torque_setpoint.xyz[2]|actuator_controls_0.control[2]",
    "psi": "vehicle_attitude.q:yaw",
    "armed": "vehicle_status.arming_state",
    "landed": "vehicle_land_detected.landed",
}


@dataclass(frozen=True, eq=False)
class LogSignals:
    """Named signals, each with its own time stamps (seconds).

    Attributes
    ----------
    signals : dict of str to (ndarray, ndarray)
        ``name -> (t, values)``, ``t`` strictly increasing.
    source : str
    report : tuple of str
        What reading did (fields chosen among alternatives, rows dropped).
    """

    signals: dict[str, tuple[FloatArray, FloatArray]]
    source: str
    report: tuple[str, ...]

    @property
    def names(self) -> tuple[str, ...]:
        """Signal names."""
        return tuple(self.signals)


@dataclass(frozen=True, eq=False)
class Segments:
    """Signals on a common grid, in contiguous segments (no gap inside a segment).

    Attributes
    ----------
    segments : list of dict of str to ndarray
        Each with a ``"t"`` column and one column per signal.
    dt : float
    report : tuple of str
    """

    segments: list[dict[str, FloatArray]]
    dt: float
    report: tuple[str, ...]

    @property
    def n_samples(self) -> int:
        """Samples in all segments."""
        return sum(int(s["t"].shape[0]) for s in self.segments)

    def split(self, fraction: float) -> tuple[Segments, Segments]:
        """The first ``fraction`` of the total time for estimation, the rest held out."""
        if not 0.0 < fraction < 1.0:
            raise ParameterError(f"the estimation fraction must be in (0, 1); got {fraction}")
        t_all = np.concatenate([s["t"] for s in self.segments])
        cut = float(np.quantile(t_all, fraction))
        first, second = [], []
        for s in self.segments:
            k = s["t"] <= cut
            if k.any():
                first.append({c: v[k] for c, v in s.items()})
            if (~k).any():
                second.append({c: v[~k] for c, v in s.items()})
        note = f"split at t = {cut:.6g} s: estimation before, validation after"
        return (Segments(first, self.dt, (*self.report, note)),
                Segments(second, self.dt, (*self.report, note)))


def _check_time(t: FloatArray, where: str) -> None:
    bad = ~np.isfinite(t)
    if bad.any():
        raise NonFiniteError(f"{where}: time is not finite at row {int(np.argmax(bad))}")
    d = np.diff(t)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0)) + 1
        kind = "duplicated" if d[k - 1] == 0 else "decreasing"
        raise ParameterError(f"{where}: time stamps must increase strictly; row {k} has a "
                             f"{kind} time stamp t = {t[k]:.9g} after {t[k - 1]:.9g}")


def read_table(path: str | Path, columns: Mapping[str, str] | Sequence[str], *,
               time: str = "t", time_scale: float = 1.0, drop_nonfinite: bool = False,
               ) -> LogSignals:
    """Read named columns of a CSV (header row) or Parquet file.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.parquet``/``.pq`` read by pyarrow, anything else as CSV.
    columns : mapping of signal name to column, or sequence of column names
    time : str
        The time column.
    time_scale : float
        Factor to seconds (``1e-6`` for microseconds).
    drop_nonfinite : bool
        Drop rows with a NaN/empty cell in a requested column (reported) instead of
        raising.

    Raises
    ------
    ParameterError
        Missing column (the message lists those there), a cell that is not a number,
        non-monotone or duplicated time stamps; not a regular file, larger than
        :data:`~adaptive_hinf._input_files.MAX_LOG_BYTES` (512 MiB), or a CSV line longer
        than ``MAX_LOG_LINE_CHARS`` (2²⁰ characters), each refused before it is read
        whole; a line :mod:`csv` cannot read.
    NonFiniteError
        NaN/inf/empty in a requested column, unless ``drop_nonfinite``.
    """
    p = Path(path)
    cols = dict(columns) if isinstance(columns, Mapping) else {c: c for c in columns}
    wanted = [time, *[c for c in cols.values() if c != time]]
    if p.suffix.lower() in (".parquet", ".pq"):
        try:
            import pyarrow as pa
            import pyarrow.parquet as pq
        except ImportError as err:
            raise ParameterError("reading Parquet needs pyarrow: pip install pyarrow") from err
        from .._input_files import MAX_LOG_BYTES, read_input_bytes

        raw = read_input_bytes(p, "Parquet", limit=MAX_LOG_BYTES)  # checked before read
        try:
            table = pq.read_table(pa.BufferReader(raw))
        except Exception as err:  # pyarrow raises its own ArrowInvalid and OSError kinds
            raise ParameterError(f"{p}: not a readable Parquet file ({err})") from err
        there = list(table.column_names)
        missing = [c for c in wanted if c not in there]
        if missing:
            raise ParameterError(f"{p}: no column(s) {', '.join(missing)}; there: "
                                 f"{', '.join(there)}")
        data = {c: np.asarray(table.column(c).to_numpy(zero_copy_only=False),
                              dtype=np.float64) for c in wanted}
    else:
        data = _read_csv(p, wanted)
    arr = np.column_stack([data[c] for c in wanted]) if data[time].size else np.zeros(
        (0, len(wanted)))
    bad = ~np.all(np.isfinite(arr), axis=1)
    report = [f"{p.name}: {arr.shape[0]} rows"]
    if bad.any():
        k = int(np.argmax(bad))
        col = wanted[int(np.argmax(~np.isfinite(arr[k])))]
        if not drop_nonfinite:
            raise NonFiniteError(f"{p}: data row {k + 1} has a non-finite {col!r} "
                                 f"({int(bad.sum())} such rows); drop them explicitly "
                                 "(drop_nonfinite=True, --drop-nan)")
        report.append(f"dropped {int(bad.sum())} row(s) with NaN/empty cells "
                      f"(first: data row {k + 1})")
        arr = arr[~bad]
    t = arr[:, 0] * time_scale
    _check_time(t, str(p))
    signals = {name: (t, arr[:, wanted.index(c)]) for name, c in cols.items()}
    return LogSignals(signals, str(p), tuple(report))


def _read_csv(p: Path, wanted: Sequence[str]) -> dict[str, FloatArray]:
    from .._input_files import MAX_LOG_BYTES, MAX_LOG_LINE_CHARS, input_lines

    try:
        with input_lines(p, "CSV", limit=MAX_LOG_BYTES, max_line=MAX_LOG_LINE_CHARS) as lines:
            return _parse_csv(p, lines, wanted)
    except csv.Error as err:  # e.g. a field beyond csv's field size limit
        raise ParameterError(f"{p}: not a readable CSV file ({err})") from None


def _parse_csv(p: Path, lines: Iterator[str], wanted: Sequence[str]) -> dict[str, FloatArray]:
    reader = csv.reader(lines)
    try:
        header = [h.strip() for h in next(reader)]
    except StopIteration:
        raise ParameterError(f"{p}: the file is empty") from None
    missing = [c for c in wanted if c not in header]
    if missing:
        raise ParameterError(f"{p}: no column(s) {', '.join(missing)}; there: "
                             f"{', '.join(header)}")
    idx = [header.index(c) for c in wanted]
    rows: list[list[float]] = []
    for line_no, row in enumerate(reader, start=2):
        if not row or all(not c.strip() for c in row):
            continue
        vals = []
        for i, c in zip(idx, wanted, strict=True):
            cell = row[i].strip() if i < len(row) else ""
            if cell == "":
                vals.append(math.nan)
                continue
            try:
                vals.append(float(cell))
            except ValueError:
                raise ParameterError(f"{p}: line {line_no}, column {c!r}: {cell!r} is "
                                     "not a number") from None
        rows.append(vals)
    a = np.asarray(rows, dtype=np.float64).reshape(-1, len(wanted))
    return {c: a[:, j] for j, c in enumerate(wanted)}


def yaw_from_quaternion(q: FloatArray) -> FloatArray:
    """Heading ``ψ = atan2(2(wz + xy), 1 − 2(y² + z²))`` of unit quaternions ``[w, x, y, z]``
    (PX4's order, Hamilton convention, body to NED), unwrapped to be continuous.

    Parameters
    ----------
    q : ndarray, shape (n, 4)
    """
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.unwrap(np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z)))


@dataclass(frozen=True)
class _LogKind:
    """How a flight log names its parts, for :func:`_pick_signals`."""

    header: str        # the report's first line
    group: str         # "topic" (ULog), "message" (DataFlash, MAVLink)
    time_key: str      # the field holding each group's time stamps
    time_scale: float  # time stamps to seconds
    where: str = ""    # appended to "none of the topic(s) ..." (the ULog instance)


def _field_values(data: Mapping[str, object], field: str, name: str, opt: str
                  ) -> FloatArray | None:
    """``field`` of a group's columns, or ``key:op`` (``q:yaw``: the heading of the
    quaternion ``q[0..3]``; ``base_mode:armed``: 1 where MAVLink's armed bit is set);
    ``None`` if absent."""
    key, _, op = field.partition(":")
    if op == "armed":  # MAVLink HEARTBEAT.base_mode: MAV_MODE_FLAG_SAFETY_ARMED (128)
        if key not in data:
            return None
        return ((np.asarray(data[key], dtype=np.float64).astype(np.int64) & 128) != 0
                ).astype(np.float64)
    if op == "yaw":
        qs = [f"{key}[{i}]" for i in range(4)]
        if not all(q in data for q in qs):
            return None
        return yaw_from_quaternion(np.column_stack(
            [np.asarray(data[q], dtype=np.float64) for q in qs]))
    if op:
        raise ParameterError(f"signal {name!r}: unknown operation {op!r} in {opt!r}; "
                             "known: ':yaw' (of a quaternion q[0..3]) and ':armed' (the "
                             "armed bit of a MAVLink base_mode)")
    return np.asarray(data[key], dtype=np.float64) if key in data else None


def _pick_signals(p: Path, fields: Mapping[str, str],
                  groups: Mapping[str, Mapping[str, object]], kind: _LogKind,
                  names: Sequence[str]) -> LogSignals:
    """``name -> "group.field|alternative"`` from a flight log's columns, one home for the
    ULog and DataFlash readers: the first alternative present is used (and reported); a
    missing one names the fields of the group that is there, or the groups there; NaN and
    repeated time stamps are dropped (reported), then the time is checked."""
    signals: dict[str, tuple[FloatArray, FloatArray]] = {}
    report = [kind.header]
    for name, spec in fields.items():
        options = [o.strip() for o in spec.split("|")]
        found = None
        for opt in options:
            group, _, field = opt.partition(".")
            data = groups.get(group)
            if data is None or kind.time_key not in data:
                continue
            values = _field_values(data, field, name, opt)
            if values is not None:
                t = np.asarray(data[kind.time_key], dtype=np.float64) * kind.time_scale
                found = (opt, t, values)
                break
        if found is None:
            present = [o for o in options if o.partition(".")[0] in groups]
            if present:
                group = present[0].partition(".")[0]
                raise ParameterError(
                    f"{p}: signal {name!r}: no field {present[0].partition('.')[2]!r} in "
                    f"{kind.group} {group!r}; its fields: "
                    f"{', '.join(k for k in groups[group] if k != kind.time_key)}")
            raise ParameterError(
                f"{p}: signal {name!r}: none of the {kind.group}(s) "
                f"{', '.join(o.partition('.')[0] for o in options)}{kind.where} is in the "
                f"log; {kind.group}s there: {', '.join(names) or 'none'}")
        opt, t, values = found
        keep = np.isfinite(values) & np.concatenate([[True], np.diff(t) > 0])
        if not keep.all():
            report.append(f"{name}: dropped {int((~keep).sum())} sample(s) with NaN or a "
                          "repeated time stamp")
        t, values = t[keep], values[keep]
        _check_time(t, f"{p}: {opt}")
        signals[name] = (t, values)
        report.append(f"{name} <- {opt} ({t.size} samples"
                      + (f", median step {1e3 * float(np.median(np.diff(t))):.3g} ms"
                         if t.size > 1 else "") + ")")
    return LogSignals(signals, str(p), tuple(report))


def _read_flight_log(p: Path, what: str) -> bytes:
    """The bytes of the flight log ``p``, through the one home of input limits
    (:func:`~adaptive_hinf._input_files.read_input_bytes`): a regular file (a FIFO, a
    device, ``/dev/zero`` or a link to one refused without blocking) of at most
    :data:`~adaptive_hinf._input_files.MAX_LOG_BYTES`, checked before a byte is parsed."""
    from .._input_files import MAX_LOG_BYTES, read_input_bytes

    raw = read_input_bytes(p, what, limit=MAX_LOG_BYTES)
    if not raw:
        raise ParameterError(f"{p}: the file is empty (0 bytes), not a {what} file")
    return raw


def _ulog_complete(p: Path, raw: bytes) -> None:
    """Raise if ``raw`` is not a ULog, or ends inside a message (a truncated download or
    a crash)."""
    if len(raw) < 16 or raw[:7] != b"ULog\x01\x12\x35":
        raise ParameterError(f"{p}: not a ULog file (bad header)")
    pos, end = 16, len(raw)
    unpack = struct.Struct("<HB").unpack_from
    while pos + 3 <= end:
        size, _ = unpack(raw, pos)
        pos += 3 + size
    if pos != end:
        raise ParameterError(f"{p}: the ULog is truncated: its last message ends "
                             f"{pos - end} byte(s) past the end of the file")


def read_ulog(path: str | Path, fields: Mapping[str, str], *, instance: int = 0
              ) -> LogSignals:
    """Read ``name -> "topic.field"`` signals from a PX4 ULog file (needs pyulog).

    Parameters
    ----------
    path : str or pathlib.Path
    fields : mapping of str to str
        ``"topic.field"`` (``"vehicle_angular_velocity.xyz[2]"``), alternatives separated
        by ``|`` (the first present is used, and reported), or ``"topic.q:yaw"`` for the
        heading of a quaternion field ``q``.
    instance : int
        The topic's multi-instance id.

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError
        From opening it.
    ParameterError
        pyulog missing; not a regular file (a FIFO, a device: ``NotARegularFileError``),
        larger than :data:`~adaptive_hinf._input_files.MAX_LOG_BYTES` (512 MiB), each
        refused before it is read; an empty, truncated or unreadable file; a topic or
        field not in the log (the message lists the topics, or the topic's fields).

    Notes
    -----
    The file is read whole (once, checked), and pyulog keeps every data message of every
    topic in memory (a topic's messages in one buffer, its fields NumPy views of it). A
    sample takes at least 6 bytes of the file (a 3-byte header, a 2-byte id, a field), so
    a log within the limit holds at most some 90 million; each one read as a signal costs
    16 bytes more (time and value as float64). Measured on a synthetic flight: a peak of
    3.2 times the file's size, 0.2 s a MiB (docs/identification.md).
    """
    try:
        from pyulog import ULog
    except ImportError as err:
        raise ParameterError("reading ULog needs pyulog: pip install 'adaptive-hinf[ulog]'"
                             ) from err
    p = Path(path)
    raw = _read_flight_log(p, "ULog")
    _ulog_complete(p, raw)
    try:
        log = ULog(io.BytesIO(raw))
    except Exception as err:  # pyulog raises ULogException, struct.error, ...
        raise ParameterError(f"{p}: not a readable ULog ({err})") from err
    if getattr(log, "file_corruption", False):
        raise ParameterError(f"{p}: pyulog reports a corrupt ULog file")
    groups = {d.name: d.data for d in log.data_list if d.multi_id == instance}
    names = sorted({d.name for d in log.data_list})
    return _pick_signals(p, fields, groups, _LogKind(
        header=f"{p.name}: ULog with {len(names)} topic(s)", group="topic",
        time_key="timestamp", time_scale=1e-6, where=f" (instance {instance})"), names)


#: ArduPilot DataFlash fields for a yaw-rate model (degrees; ``YOut`` is -1..1).
ARDUPILOT_YAW_FIELDS: dict[str, str] = {
    "r": "RATE.Y",
    "u": "RATE.YOut",
    "psi": "ATT.Yaw",
    "armed": "ARM.ArmState",
}


def _float_columns() -> defaultdict[str, array[float]]:
    """A message type's columns as a flight-log reader collects them: arrays of doubles,
    8 bytes a value (a list of Python floats takes some 40)."""
    return defaultdict(lambda: array("d"))


_DF_HEAD, _DF_FMT, _DF_FMT_LENGTH = b"\xa3\x95", 0x80, 89


def _dataflash_complete(p: Path, raw: bytes) -> None:
    """Walk the DataFlash framing (``0xA3 0x95 type`` and the length its ``FMT`` message
    gave the type) and raise where it breaks or is cut: pymavlink skips, byte by byte
    and with a line on stderr each, what forms no message."""
    if raw[:3] != _DF_HEAD + bytes([_DF_FMT]):
        raise ParameterError(f"{p}: not a DataFlash log: it does not begin with a FMT "
                             "message (0xA3 0x95 0x80)")
    defined = {_DF_FMT: _DF_FMT_LENGTH}
    length: dict[int, int] = {}  # as pymavlink: a type's length is fixed by its first message
    pos, end = 0, len(raw)
    while pos + 3 <= end:
        kind = raw[pos + 2]
        if raw[pos:pos + 2] != _DF_HEAD or kind not in defined:
            what = "no message" if raw[pos:pos + 2] != _DF_HEAD else \
                f"a message of type {kind} that no FMT message defines"
            raise ParameterError(f"{p}: not a readable DataFlash log: {what} at byte {pos} "
                                 "(a corrupt or foreign file)")
        size = length.setdefault(kind, defined[kind])
        if kind == _DF_FMT and pos + 5 <= end and raw[pos + 3] != _DF_FMT:
            if raw[pos + 4] < 3:
                raise ParameterError(f"{p}: not a readable DataFlash log: the FMT message "
                                     f"at byte {pos} gives type {raw[pos + 3]} a length of "
                                     f"{raw[pos + 4]}, less than its 3-byte header")
            defined[raw[pos + 3]] = raw[pos + 4]
        pos += size
    _check_frames_end(p, "DataFlash log", pos, end)


def _check_frames_end(p: Path, what: str, pos: int, end: int) -> None:
    """The end of a framing walk: the last message ends exactly at the end of the file."""
    if pos > end:
        raise ParameterError(f"{p}: the {what} is truncated: its last message ends "
                             f"{pos - end} byte(s) past the end of the file")
    if pos < end:
        raise ParameterError(f"{p}: the {what} is truncated: {end - pos} byte(s) at "
                             "the end form no message")


def read_dataflash(path: str | Path, fields: Mapping[str, str]) -> LogSignals:
    """Read ``name -> "MSG.Field"`` signals from an ArduPilot DataFlash ``.bin`` log (needs
    pymavlink); alternatives separated by ``|``; time from ``TimeUS``.

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError
        From opening it.
    ParameterError
        pymavlink missing; not a regular file (``NotARegularFileError``) or larger than
        :data:`~adaptive_hinf._input_files.MAX_LOG_BYTES` (512 MiB), refused before it is
        read; an empty or foreign file, bytes that form no message (a corrupt or
        truncated file), each found by walking the framing before pymavlink reads it; a
        message or field not in the log (the message lists those there).

    Notes
    -----
    pymavlink maps the file and indexes every message (some 60 bytes and 20 µs each,
    measured); the numbers of the message types asked for are kept as doubles (8 bytes,
    each at least a byte of the file). A message takes at least 3 bytes, so a log within
    the limit holds at most some 180 million. Measured on a synthetic flight: a peak of
    8.2 times the file's size, 2.2 s a MiB (docs/identification.md).
    """
    try:
        from pymavlink import DFReader
    except ImportError as err:
        raise ParameterError("reading DataFlash needs pymavlink: pip install "
                             "'adaptive-hinf[ardupilot]'") from err
    p = Path(path)
    _dataflash_complete(p, _read_flight_log(p, "DataFlash .bin"))
    try:
        reader = DFReader.DFReader_binary(str(p))
    except Exception as err:  # pymavlink raises plain Exceptions and struct errors
        raise ParameterError(f"{p}: not a readable DataFlash log ({err})") from err
    wanted = {o.strip().partition(".")[0] for spec in fields.values() for o in spec.split("|")}
    columns: dict[str, defaultdict[str, array[float]]] = {}
    while True:
        msg = reader.recv_match(type=sorted(wanted))
        if msg is None:
            break
        kind = msg.get_type()
        cols = columns.get(kind)
        if cols is None:
            cols = columns[kind] = _float_columns()
        for key, value in msg.to_dict().items():
            if isinstance(value, (int, float)):
                cols[key].append(float(value))
    names = sorted(f.name for f in reader.formats.values())
    arrays = {m: {k: np.asarray(v, dtype=np.float64) for k, v in cols.items()}
              for m, cols in columns.items()}
    return _pick_signals(p, fields, arrays, _LogKind(
        header=f"{p.name}: DataFlash log with {len(names)} message type(s)",
        group="message", time_key="TimeUS", time_scale=1e-6), names)


#: MAVLink telemetry (``.tlog``) fields for a yaw-rate model of an ArduPilot traditional
#: helicopter (rad, rad/s; ``servo4_raw`` is the tail servo's PWM in µs, the paper's θ_tr).
MAVLINK_YAW_FIELDS: dict[str, str] = {
    "r": "ATTITUDE.yawspeed",
    "u": "SERVO_OUTPUT_RAW.servo4_raw",
    "psi": "ATTITUDE.yaw",
    "armed": "HEARTBEAT.base_mode:armed",
}

#: The vehicle's clock in a MAVLink message, and its unit in seconds (in this order).
_MAVLINK_CLOCKS = (("time_boot_ms", 1e-3), ("time_usec", 1e-6))
_TLOG_TIME = "_time"


def _tlog_frames_complete(p: Path, raw: bytes) -> None:
    """Walk the ``.tlog`` framing (an 8-byte big-endian µs stamp, then one MAVLink v1 or
    v2 frame) and raise where it breaks or is cut."""
    pos, end = 0, len(raw)
    while pos < end:
        if pos + 10 > end:
            break
        magic, length = raw[pos + 8], raw[pos + 9]
        if magic == 0xFE:  # v1: magic len seq sys comp msgid payload crc(2)
            size = 8 + 6 + length + 2
        elif magic == 0xFD:  # v2: + incompat compat, 3-byte msgid, signature if flagged
            if pos + 11 > end:
                break
            size = 8 + 10 + length + 2 + (13 if raw[pos + 10] & 0x01 else 0)
        else:
            raise ParameterError(f"{p}: not a MAVLink telemetry log: no MAVLink frame at "
                                 f"byte {pos + 8} (0x{magic:02x})")
        pos += size
    _check_frames_end(p, "telemetry log", pos, end)


def read_tlog(path: str | Path, fields: Mapping[str, str], *, system: int = 1,
              component: int | None = 1) -> LogSignals:
    """Read ``name -> "MESSAGE.field"`` signals from a MAVLink telemetry log (``.tlog``,
    as MAVProxy, Mission Planner or QGroundControl record it; needs pymavlink).

    Parameters
    ----------
    path : str or pathlib.Path
    fields : mapping of str to str
        ``"ATTITUDE.yawspeed"``; array fields by index, ``"ACTUATOR_CONTROL_TARGET.
        controls[2]"``; ``"HEARTBEAT.base_mode:armed"`` for the armed bit; alternatives
        separated by ``|``.
    system, component : int
        The vehicle's MAVLink system and component id (default 1 and 1, the autopilot);
        a telemetry log also holds the ground station's own messages (system 255).
        ``component=None`` takes every component of ``system``.

    Notes
    -----
    Time is the vehicle's clock: ``time_boot_ms`` or ``time_usec`` of each message. A
    message without one (``HEARTBEAT``) is placed at its log time stamp (when the ground
    station received it) minus the median offset between the two clocks over the messages
    that have both, which the report states; its error is the telemetry latency's spread.
    When no message of ``system`` has a vehicle clock, the log's time stamps are used.
    A 32-bit ``time_usec`` wraps after 71.6 minutes (a non-increasing time error).
    Messages with a bad checksum are skipped and counted.

    The file is refused, before pymavlink reads it, if it is not a regular file
    (``NotARegularFileError``), is larger than
    :data:`~adaptive_hinf._input_files.MAX_LOG_BYTES` (512 MiB), or its framing breaks.
    pymavlink decodes every frame; the numbers of the message types asked for are kept
    as doubles (8 bytes), the other types' clock and log time only. A message takes at
    least 16 bytes of the file (the stamp and an empty MAVLink v1 frame), so a log within
    the limit holds at most some 34 million. Measured on a synthetic flight: a peak of
    5.8 times the file's size, 2.1 s a MiB (docs/identification.md).

    Raises
    ------
    FileNotFoundError, IsADirectoryError, PermissionError
        From opening it.
    ParameterError
        pymavlink missing; not a regular file, or too large; an empty file, one that is
        not a telemetry log, or is truncated; no message of ``system``; a message or
        field not in the log (the message lists those there).
    """
    try:
        from pymavlink import mavutil
    except ImportError as err:
        raise ParameterError("reading MAVLink telemetry logs needs pymavlink: pip install "
                             "'adaptive-hinf[ardupilot]'") from err
    p = Path(path)
    _tlog_frames_complete(p, _read_flight_log(p, "MAVLink .tlog"))
    try:
        conn = mavutil.mavlink_connection(str(p), dialect="ardupilotmega")
    except Exception as err:  # pymavlink raises plain Exceptions
        raise ParameterError(f"{p}: not a readable MAVLink telemetry log ({err})") from err
    asked = {o.strip().partition(".")[0] for spec in fields.values() for o in spec.split("|")}
    columns: dict[str, defaultdict[str, array[float]]] = {}
    log_time: defaultdict[str, array[float]] = _float_columns()
    bad, systems = 0, set()
    try:
        while True:
            msg = conn.recv_match()
            if msg is None:
                break
            kind = msg.get_type()
            if kind == "BAD_DATA":
                bad += 1
                continue
            systems.add(msg.get_srcSystem())
            if msg.get_srcSystem() != system or (component is not None
                                                 and msg.get_srcComponent() != component):
                continue
            cols = columns.get(kind)
            if cols is None:
                cols = columns[kind] = _float_columns()
            data = msg.to_dict()
            # A type not asked for keeps only its clock (for the offset): a MAVLink 2 frame
            # of 21 bytes, its zeros truncated, may decode to 251 numbers.
            if kind not in asked:
                for key, _ in _MAVLINK_CLOCKS:
                    if isinstance(data.get(key), int | float):
                        cols[key].append(float(data[key]))
                log_time[kind].append(float(msg._timestamp))
                continue
            for key, value in data.items():
                if isinstance(value, bool | int | float):
                    cols[key].append(float(value))
                elif isinstance(value, list | tuple) and all(
                        isinstance(v, int | float) for v in value):
                    for i, v in enumerate(value):
                        cols[f"{key}[{i}]"].append(float(v))
            log_time[kind].append(float(msg._timestamp))
    finally:
        close = getattr(conn, "close", None)
        if close is not None:
            close()
    if not columns:
        raise ParameterError(f"{p}: no MAVLink message of system {system}"
                             + ("" if component is None else f", component {component}")
                             + f"; systems there: {sorted(systems) or 'none'}")
    # One time base, the vehicle's clock; messages without one through the median offset.
    offsets = []
    clock_of: dict[str, tuple[str, float] | None] = {}
    for kind, cols in columns.items():
        clock = next(((k, sc) for k, sc in _MAVLINK_CLOCKS if k in cols), None)
        clock_of[kind] = clock
        if clock is not None:
            offsets.append(np.asarray(log_time[kind]) - np.asarray(cols[clock[0]]) * clock[1])
    offset = float(np.median(np.concatenate(offsets))) if offsets else None
    arrays: dict[str, dict[str, FloatArray]] = {}
    placed = []
    for kind, cols in columns.items():
        arr = {k: np.asarray(v, dtype=np.float64) for k, v in cols.items()}
        clock = clock_of[kind]
        if clock is not None:
            arr[_TLOG_TIME] = arr[clock[0]] * clock[1]
        else:  # without any vehicle clock, the log's own (offset 0)
            arr[_TLOG_TIME] = np.asarray(log_time[kind]) - (offset or 0.0)
            placed.append(kind)
        arrays[kind] = arr
    names = sorted(columns)
    header = (f"{p.name}: MAVLink telemetry log, {len(names)} message type(s) of system "
              f"{system}" + (f" ({bad} with a bad checksum skipped)" if bad else ""))
    log = _pick_signals(p, fields, arrays, _LogKind(
        header=header, group="message", time_key=_TLOG_TIME, time_scale=1.0), names)
    notes = [f"{kind}: no vehicle clock; placed at its log time stamp minus the median "
             f"clock offset {offset:.6f} s" if offset is not None else
             f"{kind}: no vehicle clock in any message; on the log's time stamps"
             for kind in placed if kind in asked]
    return LogSignals(log.signals, log.source, (*log.report, *notes))


Interpolation = Literal["linear", "previous"]


def resample(log: LogSignals, dt: float, *, max_gap: float | None = None,
             hold: Sequence[str] = (), t_start: float | None = None,
             t_end: float | None = None) -> Segments:
    """Put every signal on the grid ``t_0 + k dt`` and split it at gaps.

    Parameters
    ----------
    log : LogSignals
    dt : float
        Grid step in seconds.
    max_gap : float, optional
        A grid point is dropped when, for some signal, the two samples around it are more
        than ``max(max_gap, 2.5 × that signal's median step)`` apart (default
        ``max_gap = 5 dt``; the median term lets a flag logged at 10 Hz hold); the grid
        splits into segments there.
    hold : sequence of str
        Signals taken as the previous sample (flags, setpoints held by a zero-order hold);
        the others are interpolated linearly.
    t_start, t_end : float, optional
        Grid limits; default the span every signal covers.

    Raises
    ------
    ParameterError
        A non-positive ``dt``, no common time span, or no grid point left.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise ParameterError(f"dt must be > 0; got {dt}")
    gap = 5.0 * dt if max_gap is None else float(max_gap)
    if not log.signals:
        raise ParameterError("no signal to resample")
    lo = max(float(t[0]) for t, _ in log.signals.values())
    hi = min(float(t[-1]) for t, _ in log.signals.values())
    if t_start is not None:
        lo = max(lo, float(t_start))
    if t_end is not None:
        hi = min(hi, float(t_end))
    if not hi > lo:
        raise ParameterError(f"the signals share no time span (from {lo:.6g} s to "
                             f"{hi:.6g} s); check the time window and the fields")
    grid = lo + dt * np.arange(math.floor((hi - lo) / dt + 1e-9) + 1)
    ok = np.ones(grid.shape[0], dtype=bool)
    cols: dict[str, FloatArray] = {}
    for name, (t, v) in log.signals.items():
        j = np.clip(np.searchsorted(t, grid, side="right"), 1, t.size - 1)
        span = t[j] - t[j - 1]
        exact = t[j - 1] == grid
        own = 2.5 * float(np.median(np.diff(t))) if t.size > 1 else 0.0
        ok &= (span <= max(gap, own)) | exact
        if name in hold:
            cols[name] = np.where(grid >= t[j], v[j], v[j - 1])
        else:
            cols[name] = np.interp(grid, t, v)
    report = list(log.report)
    report.append(f"resampled on {grid.size} points, dt = {dt:.6g} s, from {lo:.6g} s to "
                  f"{grid[-1]:.6g} s ({', '.join(hold) or 'no signal'} held, others linear)")
    if not ok.all():
        report.append(f"dropped {int((~ok).sum())} grid point(s) in gaps longer than "
                      f"{gap:.3g} s")
    edges = np.flatnonzero(np.diff(np.concatenate([[0], ok.astype(np.int8), [0]])))
    segments = [{"t": grid[a:b], **{c: v[a:b] for c, v in cols.items()}}
                for a, b in zip(edges[::2], edges[1::2], strict=True)]
    if not segments:
        raise ParameterError("no grid point left after removing the gaps; raise max_gap")
    report.append(f"{len(segments)} segment(s)")
    return Segments(segments, float(dt), tuple(report))


def select_segments(seg: Segments, *, window: tuple[float, float] | None = None,
                    flag: str | None = None, flag_value: float | None = None,
                    flag_not: float | None = None, min_samples: int = 2) -> Segments:
    """Keep a time window and the samples where ``flag == flag_value`` (or ``!= flag_not``).

    PX4: ``flag="armed", flag_value=2`` (``arming_state`` 2 is armed), or
    ``flag="landed", flag_value=0`` for airborne. Segments shorter than ``min_samples``
    are dropped. Every choice is reported.

    Raises
    ------
    ParameterError
        The flag is not a signal, or nothing is left.
    """
    out = []
    dropped = 0
    total = seg.n_samples
    for s in seg.segments:
        keep = np.ones(s["t"].shape[0], dtype=bool)
        if window is not None:
            keep &= (s["t"] >= window[0]) & (s["t"] <= window[1])
        if flag is not None:
            if flag not in s:
                raise ParameterError(f"flag {flag!r} is not a signal; signals: "
                                     f"{', '.join(c for c in s if c != 't')}")
            if flag_value is not None:
                keep &= s[flag] == flag_value
            if flag_not is not None:
                keep &= s[flag] != flag_not
        edges = np.flatnonzero(np.diff(np.concatenate([[0], keep.astype(np.int8), [0]])))
        for a, b in zip(edges[::2], edges[1::2], strict=True):
            if b - a >= min_samples:
                out.append({c: v[a:b] for c, v in s.items()})
            else:
                dropped += b - a
    kept = sum(int(s["t"].shape[0]) for s in out)
    report = list(seg.report)
    what = []
    if window is not None:
        what.append(f"t in [{window[0]:.6g}, {window[1]:.6g}] s")
    if flag is not None:
        what.append(f"{flag} == {flag_value:g}" if flag_value is not None
                    else f"{flag} != {flag_not:g}")
    report.append(f"selected {' and '.join(what) or 'everything'}: kept {kept} of {total} "
                  f"samples in {len(out)} segment(s)"
                  + (f" ({dropped} in pieces shorter than {min_samples} dropped)"
                     if dropped else ""))
    if not out:
        raise ParameterError(f"no sample left after selecting {' and '.join(what)}")
    return Segments(out, seg.dt, tuple(report))
