"""Progress of a campaign: the package's one progress protocol, and an old text bar.

The runner only calls the :class:`CampaignProgress` methods (the protocol of
:mod:`adaptive_hinf._progress`, shared by every long job); it never prints. The command
line passes a tqdm bar (``adaptive_hinf.cli._progress``); library users pass their own
object, or nothing (:class:`NullProgress`). :class:`TextProgressBar`, the hand-written bar
the command line used before, is deprecated (removed in 0.3).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import TextIO

from .._progress import NullProgress, Progress

__all__ = ["CampaignProgress", "NullProgress", "TextProgressBar", "format_duration"]


#: The progress protocol of every long job (:class:`adaptive_hinf._progress.Progress`);
#: the campaign's name for it.
CampaignProgress = Progress


def format_duration(seconds: float) -> str:
    """``"1h02m"``, ``"3m05s"`` or ``"12s"``; ``"?"`` when unknown."""
    if not seconds >= 0 or seconds == float("inf"):
        return "?"
    s = round(seconds)
    if s >= 3600:
        return f"{s // 3600}h{(s % 3600) // 60:02d}m"
    if s >= 60:
        return f"{s // 60}m{s % 60:02d}s"
    return f"{s}s"


class TextProgressBar:
    """A one-line bar: ``label [#####.....] 4200/10000 runs  55.1 runs/s  ETA 1m45s``.

    The throughput counts the runs of this session only (not those resumed), averaged since
    the first finished chunk; the ETA is the remaining runs at that rate.

    Parameters
    ----------
    stream : text stream
        Where to write (the CLI passes ``sys.stderr``).
    width : int
        Characters of the bar.
    clock : callable, optional
        Returns seconds (``time.monotonic``); injectable for tests.

    .. deprecated:: 0.2
        The command line uses tqdm now; pass a ``tqdm``-backed object of your own or
        ``adaptive_hinf.cli._progress.TqdmProgress``. Removed in 0.3.
    """

    def __init__(self, stream: TextIO, *, width: int = 30,
                 clock: Callable[[], float] = time.monotonic) -> None:
        from .._deprecation import warn_renamed

        warn_renamed("TextProgressBar", "a tqdm bar (adaptive_hinf.cli._progress.TqdmProgress)")
        self._stream = stream
        self._width = width
        self._clock = clock
        self._total = 0
        self._done = 0
        self._session = 0
        self._t0 = 0.0
        self._label = ""
        self._tty = bool(getattr(stream, "isatty", lambda: False)())

    @property
    def throughput(self) -> float:
        """Runs per second of this session (0 before the first update)."""
        elapsed = self._clock() - self._t0
        return self._session / elapsed if elapsed > 0 and self._session else 0.0

    @property
    def eta(self) -> float:
        """Seconds left at the current throughput (``inf`` if unknown)."""
        rate = self.throughput
        return (self._total - self._done) / rate if rate > 0 else float("inf")

    def line(self) -> str:
        """The current bar as text."""
        frac = self._done / self._total if self._total else 1.0
        filled = round(frac * self._width)
        bar = "#" * filled + "." * (self._width - filled)
        return (f"{self._label} [{bar}] {self._done}/{self._total} runs  "
                f"{self.throughput:.1f} runs/s  ETA {format_duration(self.eta)}")

    def _emit(self, final: bool = False) -> None:
        end = "\n" if final or not self._tty else ""
        prefix = "\r" if self._tty else ""
        self._stream.write(prefix + self.line() + end)
        self._stream.flush()

    def start(self, *, total: int, done: int, label: str) -> None:
        self._total, self._done, self._session = total, done, 0
        self._label = label
        self._t0 = self._clock()
        self._emit()

    def advance(self, runs: int) -> None:
        self._done += runs
        self._session += runs
        self._emit()

    def finish(self) -> None:
        self._emit(final=True)
