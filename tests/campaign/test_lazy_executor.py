"""LazyExecutor's background start and close: the first task waits for the start and gets
its error; nothing runs after the close; the context's exit waits for either."""

from __future__ import annotations

import contextlib
import threading
import time
from collections.abc import Iterator
from typing import Any

import pytest

from adaptive_hinf.campaign import runner
from adaptive_hinf.campaign.runner import InProcessExecutor, LazyExecutor


class _Recorder:
    def __init__(self, *, fail: bool = False, delay: float = 0.0) -> None:
        self.fail, self.delay = fail, delay
        self.events: list[str] = []
        self.threads: list[str] = []

    @contextlib.contextmanager
    def open(self, **kwargs: Any) -> Iterator[Any]:
        self.threads.append(threading.current_thread().name)
        time.sleep(self.delay)
        if self.fail:
            raise ConnectionError("no scheduler")
        self.events.append("open")
        ex = InProcessExecutor()
        ex.warm_up = lambda: self.events.append("warm")  # type: ignore[attr-defined]
        try:
            yield ex
        finally:
            time.sleep(self.delay)
            self.events.append("close")


def test_background_start_is_waited_for_and_used(monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _Recorder(delay=0.2)
    monkeypatch.setattr(runner, "open_executor", rec.open)
    with LazyExecutor(n_workers=2) as ex:
        ex.start_in_background()
        assert ex.started
        out = list(ex.map_unordered(lambda a, b: a + b, [(1,), (2,)], shared=(10,)))
        assert sorted(out) == [11, 12]
        assert rec.events == ["open", "warm"]  # one executor, started (and warmed) once
        assert rec.threads == ["start executor"]
    assert rec.events == ["open", "warm", "close"]


def test_background_start_error_reaches_the_first_task(
        monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _Recorder(fail=True)
    monkeypatch.setattr(runner, "open_executor", rec.open)
    with LazyExecutor(n_workers=2) as ex:
        ex.start_in_background()
        with pytest.raises(ConnectionError, match="no scheduler"):
            ex.start()


def test_background_close_ends_the_executor_and_refuses_tasks(
        monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _Recorder(delay=0.3)
    monkeypatch.setattr(runner, "open_executor", rec.open)
    with LazyExecutor(n_workers=2) as ex:
        assert list(ex.map_unordered(lambda a: a, [(1,)])) == [1]
        ex.close_in_background()
        assert rec.events == ["open"]  # the close runs meanwhile...
        with pytest.raises(RuntimeError, match="closed"):
            ex.start()
    assert rec.events == ["open", "close"]  # ...and the exit waited for it


def test_close_without_start_starts_nothing(monkeypatch: pytest.MonkeyPatch) -> None:
    rec = _Recorder()
    monkeypatch.setattr(runner, "open_executor", rec.open)
    with LazyExecutor(n_workers=2) as ex:
        ex.close_in_background()
    assert rec.events == []
