"""Files other programs read and write: motion capture, MMD, VRM and glTF.

Owns: ``bvh`` (read and write BVH; Euler angles exist only here), ``vmd`` and
``pmx``/``mmd`` (MMD's motion and model files and its rig), ``takes`` (any
motion file as a take on the canonical humanoid), ``export`` (the one entry
point for writing a dance), and the writers ``vmd_write``, ``vrma``, ``gltf``
with their common ``resample``.

May import: the base modules and ``engine.motion``.
"""
