"""A minimal ArduPilot DataFlash (.bin) writer for tests.

Each message is ``0xA3 0x95 type`` and a packed little-endian body; the ``FMT`` message
(type 128, format ``BBnNZ``) defines every type, itself first. pymavlink's
``DFReader_binary`` reads what this writes (the tests check it round-trips).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

_HEAD = b"\xa3\x95"
_CODES = {"Q": "Q", "f": "f", "B": "B", "d": "d", "i": "i", "I": "I", "h": "h", "H": "H"}


def _fmt(type_id: int, length: int, name: str, fmt: str, cols: str) -> bytes:
    return _HEAD + bytes([128]) + struct.pack("<BB4s16s64s", type_id, length, name.encode(),
                                              fmt.encode(), cols.encode())


def write_dataflash(path: str | Path,
                    messages: Mapping[str, tuple[str, Sequence[str], Mapping[str, np.ndarray]]],
                    ) -> Path:
    """Write ``messages``: name -> (format letters, column names, columns); the first
    column must be ``TimeUS`` (format ``Q``)."""
    out = bytearray(_fmt(128, 89, "FMT", "BBnNZ", "Type,Length,Name,Format,Columns"))
    rows: list[tuple[int, int, bytes]] = []
    for type_id, (name, (fmt, cols, data)) in enumerate(messages.items(), start=130):
        pack = struct.Struct("<" + "".join(_CODES[c] for c in fmt))
        out += _fmt(type_id, 3 + pack.size, name, fmt, ",".join(cols))
        n = len(data[cols[0]])
        for k in range(n):
            values = [np.asarray(data[c])[k].item() for c in cols]
            rows.append((int(values[0]), type_id, _HEAD + bytes([type_id]) + pack.pack(*values)))
    for _, _, payload in sorted(rows, key=lambda r: (r[0], r[1])):
        out += payload
    p = Path(path)
    p.write_bytes(bytes(out))
    return p
