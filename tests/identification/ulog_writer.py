"""A minimal ULog writer for tests (the format of docs.px4.io, "ULog File Format").

Writes the 16-byte header, the flag-bits message ``B``, one format ``F`` and subscription
``A`` per topic and the data ``D`` messages in time order. Field types: ``uint64_t``,
``float``, ``uint8_t``, ``bool`` and fixed arrays ``float[n]``. pyulog reads what this
writes (the tests check it round-trips).
"""

from __future__ import annotations

import struct
from collections.abc import Mapping, Sequence
from pathlib import Path

import numpy as np

_CODES = {"uint64_t": "Q", "float": "f", "uint8_t": "B", "bool": "?", "int32_t": "i",
          "double": "d"}


def _msg(kind: bytes, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), kind[0]) + payload


def write_ulog(path: str | Path,
               topics: Mapping[str, tuple[Sequence[tuple[str, str]], Mapping[str, np.ndarray]]],
               ) -> Path:
    """Write ``topics``: name -> (fields [(type, name)] without timestamp, columns).

    ``columns`` holds ``"timestamp"`` (microseconds, uint64) and one array per field
    (shape (n,) or (n, k) for ``type[k]``).
    """
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", 0))
    out += _msg(b"B", bytes(16) + struct.pack("<QQQ", 0, 0, 0))
    key = b"char[9] sys_name"
    out += _msg(b"I", bytes([len(key)]) + key + b"synthetic")
    rows: list[tuple[int, int, bytes]] = []
    for name, (fields, _) in topics.items():  # definitions: every format first
        fmt = name + ":uint64_t timestamp;" + "".join(f"{t} {f};" for t, f in fields)
        out += _msg(b"F", fmt.encode())
    for msg_id, name in enumerate(topics):  # the data section starts with subscriptions
        out += _msg(b"A", struct.pack("<BH", 0, msg_id) + name.encode())
    for msg_id, (fields, cols) in enumerate(topics.values()):
        ts = np.asarray(cols["timestamp"], dtype=np.uint64)
        pack = "<Q"
        for t, _ in fields:
            base, _, count = t.partition("[")
            pack += (count.rstrip("]") if count else "") + _CODES[base]
        for k in range(ts.shape[0]):
            values: list[object] = [int(ts[k])]
            for t, f in fields:
                v = np.asarray(cols[f])[k]
                values.extend(np.atleast_1d(v).tolist() if "[" in t else [v.item()])
            rows.append((int(ts[k]), msg_id, struct.pack("<H", msg_id)
                         + struct.pack(pack, *values)))
    for _, _, payload in sorted(rows, key=lambda r: (r[0], r[1])):
        out += _msg(b"D", payload)
    p = Path(path)
    p.write_bytes(bytes(out))
    return p
