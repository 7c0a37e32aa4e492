"""A dance for a song: segments chosen and joined (SPEC §5).

Owns: ``compose`` (``Dance``: the path through the library, time-warped onto
the song's beats, feet planted), ``connect`` (connectivity between segments)
and ``evaluate`` (the field's figures: Beat Align Score, join smoothness,
skating).

May import: the base modules, ``engine.motion``, ``engine.formats``,
``engine.music``, ``engine.library`` and ``engine.search``.
"""
