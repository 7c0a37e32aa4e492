"""The built-in demo, made by the project's own code: a synthesised song and a library of procedural moves.

Owns: ``bundle`` (``ensure_demo``: writes and imports the demo once),
``moves`` (the procedural takes) and ``synth`` (the song).

May import: any domain package of the engine (not ``engine.cli`` or ``engine.experiments``).
"""
