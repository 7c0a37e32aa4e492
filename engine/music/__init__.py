"""A song: decoding, beats, bars and loudness.

Owns: ``song`` (``Song``: the beat tracker, bars, intensity, the analysis
cache), ``audio`` (decoding, streamed features, the waveform pyramid) and
``beat_grid`` (the creator's edits to a grid, beat by beat).

May import: the engine's base modules only (music knows nothing of motion).
"""
