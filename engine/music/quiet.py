"""libsndfile's MP3 decoder (libmpg123) kept from writing on the terminal.

libmpg123 prints its notes on a damaged MP3 ("Note: Illegal Audio-MPEG-Header
0x… at offset …", "Trying to resync…", "[src/libmpg123/id3.c…] warning: …")
straight to the process's standard error, below Python, so neither
``warnings`` nor ``sys.stderr`` can hold them back. The command line promises
one line per problem, and the editor's terminal should not fill with them, so
every call into libsndfile runs inside :func:`decoder_quiet`: file descriptor
2 points at a temporary file for the call, and whatever else was written there
meanwhile (another thread's message) is passed on afterwards; only the
decoder's own lines are dropped.
"""
from __future__ import annotations

import os
import re
import sys
import tempfile
import threading
from contextlib import contextmanager

_LOCK = threading.RLock()
_DEPTH = [0]
_CHATTER = re.compile(rb"^(Note: |Warning: |\[src/libmpg123/|\[.*mpg123.*\] |Error: .*(MPEG|mpg123))")


def decoder_chatter(line: bytes) -> bool:
    """Whether ``line`` (bytes, with or without its newline) is one of libmpg123's notes."""
    return bool(_CHATTER.match(line.lstrip()))


@contextmanager
def decoder_quiet():
    """Run the block with fd 2 captured; pass on afterwards every line that is not the decoder's."""
    with _LOCK:
        if _DEPTH[0]:  # already captured further out
            _DEPTH[0] += 1
            try:
                yield
            finally:
                _DEPTH[0] -= 1
            return
        try:
            sys.stderr.flush()
            saved = os.dup(2)
        except (OSError, ValueError, AttributeError):  # no fd 2 (a windowed build): nothing to keep quiet
            yield
            return
        capture = tempfile.TemporaryFile()
        _DEPTH[0] = 1
        try:
            os.dup2(capture.fileno(), 2)
            yield
        finally:
            _DEPTH[0] = 0
            try:
                sys.stderr.flush()
            except (OSError, ValueError):
                pass
            os.dup2(saved, 2)
            os.close(saved)
            capture.seek(0)
            kept = b"".join(line for line in capture.read().splitlines(True) if not decoder_chatter(line))
            capture.close()
            if kept:
                os.write(2, kept)
