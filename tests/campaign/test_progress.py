"""The text progress bar: throughput and time left (oracle: arithmetic with a fake clock)."""

from __future__ import annotations

import io

import pytest

from adaptive_hinf.campaign import TextProgressBar
from adaptive_hinf.campaign.progress import format_duration


class Clock:
    def __init__(self) -> None:
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


def test_throughput_and_eta() -> None:
    out, clock = io.StringIO(), Clock()
    with pytest.warns(DeprecationWarning, match="TextProgressBar is deprecated"):
        bar = TextProgressBar(out, clock=clock)
    bar.start(total=1000, done=200, label="c")  # 200 resumed, not in the throughput
    clock.now += 10.0
    bar.advance(100)
    assert bar.throughput == 10.0
    assert bar.eta == 70.0
    assert "300/1000 runs" in bar.line() and "10.0 runs/s" in bar.line()
    assert "ETA 1m10s" in bar.line()
    bar.finish()
    assert out.getvalue().count("\n") == 3  # not a tty: one line per update


def test_format_duration() -> None:
    assert format_duration(5) == "5s"
    assert format_duration(125) == "2m05s"
    assert format_duration(3720) == "1h02m"
    assert format_duration(float("inf")) == "?"
