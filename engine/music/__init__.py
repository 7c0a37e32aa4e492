"""A song: decoding, beats, bars and loudness.

Owns: ``song`` (``Song``: a song's grid, bars and intensity), ``song_analysis``
(decoding and tracking once, and the analysis cache), ``beat_tracking`` (the
beat tracker and its confidence), ``bars`` (downbeat, bars and their loudness),
``audio`` (decoding, streamed features, the waveform pyramid) and
``beat_grid`` (the creator's edits to a grid, beat by beat).

May import: the engine's base modules only (music knows nothing of motion).
"""
