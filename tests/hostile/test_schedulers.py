"""Issue 19, item 5: ``--scheduler`` answers within its stated timeout with a true message.

Before: a listener that accepts and never answers held the CLI 94 s (the message said
"within 10 s"); a listener that is not Dask gave "out of memory; make the problem smaller"
and a Dask traceback; ``tls://`` without TLS settings was an internal error with a
traceback; ``inproc://x`` waited 29 s and printed a traceback.

Oracle: exit status 69 (``EX_UNAVAILABLE``, the scheduler) or 2 (a bad address), one
``error:`` line saying what happened, no traceback, and the subprocess ends well within
its 60 s timeout (a hang fails the test).
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest

from .conftest import one_line_error, run_cli, tiny_campaign

pytest.importorskip("distributed")


def _listener(reply: bytes | None) -> Iterator[int]:
    """A local TCP listener that accepts and then says ``reply`` (or nothing, ever)."""
    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(8)
    held: list[socket.socket] = []

    def serve() -> None:
        while True:
            try:
                conn, _ = server.accept()
            except OSError:
                return
            held.append(conn)
            if reply is not None:
                try:
                    conn.sendall(reply)
                except OSError:
                    pass

    threading.Thread(target=serve, daemon=True).start()
    try:
        yield server.getsockname()[1]
    finally:
        server.close()
        for conn in held:
            conn.close()


@pytest.fixture
def silent_port() -> Iterator[int]:
    yield from _listener(None)


@pytest.fixture
def junk_port() -> Iterator[int]:
    yield from _listener(b"\xff" * 64 + b"HTTP/1.1 200 OK\r\n\r\n" * 64)


def _campaign(tmp_path: Path, address: str):
    return run_cli("campaign", tiny_campaign(tmp_path), "--out", tmp_path / "o", "--quiet",
                   "--scheduler", address, timeout=60)


@pytest.mark.slow  # waits out the connection deadline (16 s of wall, idle CPU)
def test_a_listener_that_never_answers(tmp_path, silent_port):
    one_line_error(_campaign(tmp_path, f"tcp://127.0.0.1:{silent_port}"), 69,
                   "no Dask scheduler answered within 10 s")


def test_a_listener_that_is_not_dask(tmp_path, junk_port):
    proc = _campaign(tmp_path, f"tcp://127.0.0.1:{junk_port}")
    one_line_error(proc, 69, "is it a Dask scheduler")
    assert "out of memory" not in proc.stderr


def test_tls_without_tls_settings(tmp_path, silent_port):
    one_line_error(_campaign(tmp_path, f"tls://127.0.0.1:{silent_port}"), 69, "TLS")


def test_an_inproc_address_is_refused_at_once(tmp_path):
    one_line_error(_campaign(tmp_path, "inproc://x"), 2, "inproc://")
