"""A group: two to six dancers on one song, placed on a stage, never passing through each other.

Owns ``bodies`` (each body as capsules; clearance and intersection frames between two bodies),
``stage`` (spots, formation presets and keyframes, each dancer's spot track, placing a motion
on it), ``solve`` (staggered travel, curved paths, wider spacing when bodies overlap, and the
report of what was done and what could not be), ``modes`` (unison, mirror, canon, each their
own over a span of bars), ``evaluate`` (the group figures), ``export`` (each dancer's file, or one scene) and ``group`` (``GroupDance``,
``generate_group``). Stage coordinates: metres on the floor, x to the audience's right, z
towards the audience (the front edge at z = +depth/2), facing 0 = facing the audience (+Z,
the canonical humanoid's rest heading), positive facing turning about +Y (from +Z towards +X).

May import: the base modules, ``engine.motion``, ``engine.formats``, ``engine.music``,
``engine.library``, ``engine.search`` and ``engine.dance``.
"""

# At most this many dancers in a group (issue 26).
MAX_DANCERS = 6
# Each dancer's colour in a new group, in timeline order (the Okabe–Ito palette, told apart
# with colour-blind eyes too; engine.project gives new dancers these).
DANCER_COLOURS = ("#e69f00", "#56b4e9", "#009e73", "#f0e442", "#cc79a7", "#d55e00")
