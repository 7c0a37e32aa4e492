"""Digests: SHA-256 of a file's bytes and of arrays, written once.

A file digest names a source (a song, a BVH take, the demo's song) by its
content, so a renamed file is still known and a changed one is not. An array
digest names in-memory data (a motion made by a script, a generated dance)
for the same purposes, and for exact state comparison in tests.
"""
from __future__ import annotations

import hashlib

import numpy as np

_CHUNK = 1 << 20  # read 1 MiB at a time: a 500 MB take never sits in memory whole


def file_sha256(path) -> str:
    """Hex SHA-256 of the file's bytes, read in chunks. Raises ``OSError``."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(_CHUNK), b""):
            h.update(chunk)
    return h.hexdigest()


def array_digest(*parts) -> str:
    """Hex SHA-256 of arrays and numbers, in order.

    An array counts by its bytes in C order (its dtype as given: cast before
    calling when two dtypes must digest alike); a number by ``repr(float(x))``.
    """
    h = hashlib.sha256()
    for p in parts:
        if isinstance(p, np.ndarray):
            h.update(np.ascontiguousarray(p).tobytes())
        else:
            h.update(repr(float(p)).encode())
    return h.hexdigest()
