"""The one progress protocol: an injected observer that long jobs report to.

A long computation (a campaign's runs, the worst-case search, the bisection of
:func:`~adaptive_hinf.synthesis.certify_max_sample_time`) takes ``progress=`` an object
with these three methods and only calls them; it never prints and never imports a
progress-bar library. The command line passes a tqdm bar
(:class:`adaptive_hinf.cli._progress.TqdmProgress`); library users pass their own object
or nothing (:class:`NullProgress`). A notebook user can adapt tqdm in five lines, as the
CLI does.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["NullProgress", "Progress"]


@runtime_checkable
class Progress(Protocol):
    """What a long job reports: a start, increments, an end.

    ``start`` may be called again for the next stage of the same job (a campaign's runs,
    then its worst-case search); each stage ends with ``finish``.
    """

    def start(self, *, total: int, done: int, label: str) -> None:
        """``total`` steps in all, ``done`` already finished (resumed), what is running."""

    def advance(self, runs: int) -> None:
        """``runs`` more steps finished."""

    def finish(self) -> None:
        """No more updates for this stage."""


class NullProgress:
    """Reports nothing (the default of every job)."""

    def start(self, *, total: int, done: int, label: str) -> None:
        return None

    def advance(self, runs: int) -> None:
        return None

    def finish(self) -> None:
        return None
