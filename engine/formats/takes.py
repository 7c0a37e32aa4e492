"""Any motion file the product reads, as a take on the canonical humanoid.

``load_take_with_info(path)`` is what library import calls: a BVH file is read
(:mod:`engine.formats.bvh`) and retargeted (:mod:`engine.motion.retarget`); a
VMD dance is played on the MMD rig (:mod:`engine.formats.vmd`); the format
table (:mod:`engine.formats.table`) says which reader a suffix takes. Both raise only
``InputError`` naming the file.
"""
from __future__ import annotations

from engine.errors import InputError
from engine.formats.bvh import read_bvh
from engine.formats.table import by_name, for_path, read_options, readable
from engine.messages import msg
from engine.motion.key_joints import clip_name
from engine.motion.retarget import RetargetInfo, retarget_with_info
from engine.motion.skeleton import Motion

def load_canonical(path) -> Motion:
    """Read a BVH file and retarget it onto the canonical humanoid (metres, Y-up).

    Raises only :class:`InputError`. What reading repaired is lost here: callers
    that report to a user take :func:`load_canonical_with_info` and show
    ``info.warnings``.
    """
    return load_canonical_with_info(path)[0]


def load_canonical_with_info(path) -> tuple[Motion, RetargetInfo]:
    """:func:`load_canonical` with its :class:`RetargetInfo` (``warnings``: what reading repaired)."""
    data = read_bvh(path)
    try:
        return retarget_with_info(data, path)
    except InputError:
        raise
    except MemoryError:
        raise InputError(path, msg("retarget.too_large", "too large to retarget in the memory available")) from None
    except Exception as err:  # a skeleton nobody foresaw: still one line for the user, the cause kept for logs
        raise InputError(path, msg("retarget.failed", "cannot be retargeted ({error}); please report this file",
                                   error=f"{type(err).__name__}: {clip_name(str(err), 120)}")) from err


def load_take_with_info(path, **options) -> tuple[Motion, RetargetInfo]:
    """``(Motion, RetargetInfo)`` of a motion file, read by the format its suffix names
    (:mod:`engine.formats.table`): what library import calls. A file named with another
    suffix is read as BVH (mocap BVH is often saved as ``.txt``).

    ``options``: read options (:func:`engine.formats.table.read_options`, e.g. ``model``
    for VMD); each format's reader gets those it has, so a BVH ignores ``model``.
    An option no readable format has raises ``ValueError``."""
    return take_format(path).reader()(path, **options_for(path, options))


def take_format(path):
    """The :class:`engine.formats.table.Format` that reads ``path`` (BVH for an unknown suffix)."""
    return for_path(path, readable()) or by_name("bvh")


def options_for(path, options: dict) -> dict:
    """The read ``options`` that ``path``'s format takes and that are given (not None):
    ``{"model": ...}`` for a VMD, ``{}`` for a BVH. An option no readable format has
    raises ``ValueError``."""
    known = {o.name for o in read_options()}
    unknown = sorted(set(options) - known)
    if unknown:
        raise ValueError(f"no reader has the option {', '.join(unknown)} (they have: {', '.join(sorted(known)) or 'none'})")
    takes = take_format(path).read_defaults()
    return {k: v for k, v in options.items() if k in takes and v is not None}
