"""The engine jobs the editor starts: each factory packages long engine work as a
``job(progress) -> result`` callable for ``app.workers``.

A job reads only what it was given, never the model, so it can run on a worker
thread; the document controller starts it and applies its result on the GUI
thread (``app.document``). Jobs that read the model's search or preview state are
built beside that state (the model's search jobs, ``Previews.fit_page_job``).
"""
from __future__ import annotations

from typing import Optional

from .project import DEFAULT_SETTINGS, ProjectModel


def song_job(path, cache_dir):
    """Analyse the song at ``path`` (cached by content in ``cache_dir``) -> Song."""
    from engine.music.song import Song

    def job(progress):
        return Song.load(path, cache_dir=cache_dir, progress=progress)

    return job


def project_song_job(path, cache_dir, d: dict):
    """Analyse the song of the project document ``d`` and check that its saved beat grid fits it
    (``InputError`` if it does not) -> the analysed Song (the grid is applied when the project is
    installed): ``engine.project.load_song``, as the command line loads it."""
    from engine import project as project_file

    def job(progress):
        return project_file.load_song(d, path, cache_dir=cache_dir, progress=progress)

    return job


def open_library(path):
    """Open (or create) the library at ``path`` (fast: features are cached in it)."""
    from engine.library.store import Library

    return Library.open(path)


def rebuild_library_job(path, sources=None):
    """Make the library at ``path`` again from its BVH files (``engine.library.rebuild.rebuild``;
    the old file is moved aside, never deleted) -> (Library, ImportReport)."""
    from engine.library.rebuild import rebuild

    def job(progress):
        return rebuild(path, sources, progress=progress)

    return job


def import_job(library, paths, model=None, song=None, offset=None):
    """Import motion files/folders into ``library`` -> ImportReport (``model``: the PMX/PMD
    every VMD among them is read on, or None: the standard MMD skeleton; ``song``: the song
    they were danced to, cut on its bars at ``offset`` s, None: found from the motion)."""

    def job(progress):
        return library.import_paths([str(p) for p in paths], model=model, song=song, offset=offset,
                                    progress=progress)

    return job


def demo_job(data_dir, cache_dir, settings: Optional[dict] = None):
    """The built-in demo, made on first use -> (DemoPaths, Library, Song, Dance):
    the dance it opens with is generated too (with ``settings``, default the defaults)."""
    settings = dict(DEFAULT_SETTINGS, **(settings or {}))

    def job(progress):
        from engine.demo import bundle as demo
        from engine.library.store import Library

        from ..startup_marks import mark

        mark("demo job")
        paths = demo.ensure_demo(data_dir=data_dir, progress=progress.sub(0.0, 0.75), song_cache_dir=cache_dir,
                                 aside=True)  # built by another process: the window is built meanwhile
        mark("demo made")
        lib = Library.open(paths.library_path)
        mark("library opened")
        song = demo.load_song(paths, cache_dir=cache_dir, progress=progress.sub(0.75, 0.9))  # its known beats
        mark("song loaded")
        dance = demo.first_dance(lib, song, music_weight=float(settings["music_weight"]), fps=float(settings["fps"]),
                                 progress=progress.sub(0.9, 1.0), cache_dir=cache_dir)
        mark("dance generated")
        return paths, lib, song, dance

    return job


def generate_job(model: ProjectModel):
    """``(inputs, job)`` for Generate: ``job(progress)`` fills every dancer's free bars. One
    dancer -> ``[Dance]``; a group -> its ``engine.group.group.GroupDance``
    (``engine.group.group.generate_group``: the model's modes, formations, contacts and hold on
    spot, each dancer's locked bars kept; each dancer's ``Dance`` in ``.dancers[i].dance``; the bars
    its overlaps left cover measured here, off the GUI thread, in ``.overlaps``).
    ``inputs`` (library, song, each dancer's locked bars) say what the dances were made from,
    so the caller can check they still hold."""
    from engine.dance import compose

    library, song = model.library, model.song
    locked = [dict(model.locked_assignments(k)) for k in range(model.n_dancers)]
    mw = float(model.settings["music_weight"])
    fps = int(model.settings["fps"])
    if len(locked) > 1:
        return (library, song, locked), _group_job(model, library, song, locked, mw, fps)

    def job(progress):
        return [compose.generate(library, song, locked[0], music_weight=mw, fps=fps, progress=progress)]

    return (library, song, locked), job


def _group_job(model: ProjectModel, library, song, locked, music_weight: float, fps: int):
    from engine.group.group import generate_group
    from engine.group.project import group_options

    options = group_options(model.group, len(locked), len(song.bar_beats))
    names, colours = model.dancer_names(), [d.colour for d in model.dancers()]

    def job(progress):
        group = generate_group(library, song, len(locked), **options, locked=locked, names=names, colours=colours,
                               music_weight=music_weight, fps=fps, progress=progress, overlaps=True)
        return group

    return job
