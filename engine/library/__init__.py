"""The motion library: takes cut into one-bar segments, with the features search compares.

Owns: ``store`` (``Library``, ``Segment``: the SQLite file and its import),
``repair`` (file-health checks and the sources manifest), ``rebuild`` (making
a library again from its files), ``motion_beats`` (a take's own beats, tempo
and segment boundaries), ``features`` (per-segment features, SPEC §3) and
``signatures`` (the eigen and "moves" signatures stored per segment).

May import: the base modules, ``engine.motion`` and ``engine.formats``.
"""
