"""The built-in demo, made by the project's own code: a synthesised song and a library of procedural moves.

Owns: ``bundle`` (``ensure_demo``: writes and imports the demo once),
``moves`` (the procedural takes), ``synth`` (the song) and ``routine`` (a
several-dancer routine of the demo's moves, a style to add to a library when
measuring the search: ``experiment style --generated-routine``).

May import: any domain package of the engine (not ``engine.cli`` or ``engine.experiments``).
"""
