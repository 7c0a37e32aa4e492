"""Write-temp-then-rename, the one way the engine writes a user's files."""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path


@contextlib.contextmanager
def replacing(path, *, suffix: str = ".tmp", mode: int = 0o644):
    """Yield a temporary path beside ``path``; when the block ends it replaces ``path`` atomically.

    If the block raises, the temporary file is removed and ``path`` is untouched,
    so a reader never sees a half-written file. ``suffix`` matters to writers that
    pick a format from the name (matplotlib, ``np.savez``).
    """
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        os.chmod(tmp, mode)  # mkstemp makes it private; these are the user's ordinary files
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
