"""A dance for a song: segments chosen and joined (SPEC §5).

Owns: ``compose`` (``Dance``: the path through the library, time-warped onto
the song's beats, feet planted), ``connect`` (connectivity between segments)
and ``evaluate`` (the field's figures: Beat Align Score, join smoothness,
skating).

May import: the base modules, ``engine.motion``, ``engine.formats``,
``engine.music``, ``engine.library`` and ``engine.search``.
"""

# The defaults of a dance, here so that the editor's settings can name them without importing
# the generator (``engine.dance.compose`` re-exports them).
# λ. Measured on four real songs with the test-data library (issue 5, second
# round, after the motion-tempo estimates changed): λ = 1 kept every song's
# beat-align margin over its control ≥ 0.15 (mean 0.20) and every join ratio
# ≤ 1.23, while raising the intensity correlation from −0.10 (λ = 0) to 0.63;
# λ = 2 correlates better (0.88) but lost the beat margin on two songs. λ = 0
# is the paper exactly.
DEFAULT_MUSIC_WEIGHT = 1.0
DEFAULT_FPS = 30  # a dance's frames per second unless asked otherwise (the editor's and generate's default)
