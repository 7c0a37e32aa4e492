"""Files other programs read and write: motion capture, MMD, VRM and glTF.

Owns: ``bvh`` (read and write BVH; Euler angles exist only here), ``vmd`` and
``pmx``/``mmd`` (MMD's motion and model files and its rig), ``takes`` (any
motion file as a take on the canonical humanoid), ``table`` (the one table of
formats: names, suffixes, readers, writers and their options with defaults;
adding a format is one module and one row), and the writers ``vmd_write``,
``vrma``, ``gltf``, ``csv_positions`` with their common ``resample``.

May import: the base modules and ``engine.motion``.
"""
