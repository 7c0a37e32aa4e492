"""Write-temp-then-rename, the one way the engine writes a user's files."""
from __future__ import annotations

import contextlib
import os
import tempfile
from pathlib import Path

from engine.messages import msg
from engine.errors import CannotWrite, InputError


def _why(err: OSError) -> str:
    if isinstance(err, FileNotFoundError):
        return msg("write.no_folder", "cannot write: the folder does not exist")
    if isinstance(err, PermissionError):
        return msg("write.permission", "cannot write: permission denied")
    if isinstance(err, IsADirectoryError):
        return msg("write.folder", "cannot write: it is a folder")
    return msg("write.other", "cannot write: {reason}", reason=err.strerror or err)


@contextlib.contextmanager
def replacing(path, *, suffix: str = ".tmp", mode: int = 0o644):
    """Yield a temporary path beside ``path``; when the block ends it replaces ``path`` atomically.

    A file that is replaced keeps its permissions (a project the user made private stays
    private); a new one gets ``mode``.

    If the block raises, the temporary file is removed and ``path`` is untouched,
    so a reader never sees a half-written file. ``suffix`` matters to writers that
    pick a format from the name (matplotlib, ``np.savez``). A failed write (no
    such folder, no permission, disk full, a folder in the way) raises
    ``CannotWrite`` naming ``path``.
    """
    path = Path(path)
    if path.is_dir():
        raise CannotWrite(path, msg("write.folder", "cannot write: it is a folder"))
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    except OSError as err:
        raise CannotWrite(path, _why(err)) from None
    os.close(fd)
    try:
        mode = path.stat().st_mode & 0o7777  # what the file being replaced has
    except OSError:
        pass  # a new file
    try:
        try:
            os.chmod(tmp, mode)  # mkstemp makes it private; these are the user's ordinary files
            yield Path(tmp)
            os.replace(tmp, path)
        except InputError:
            raise
        except OSError as err:
            raise CannotWrite(path, _why(err)) from None
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
