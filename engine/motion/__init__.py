"""Motion on a skeleton: the data shapes and what is done to them, independent of any file format.

Owns: ``skeleton`` (``Skeleton``, ``Motion``, the canonical humanoid, forward
kinematics, mirroring), ``quat`` (xyzw quaternions), ``joint_names`` (the alias
table), ``retarget`` (any humanoid onto the canonical one; its steps in
``key_joints``, ``rig`` and ``bone_frames``) and ``contacts``
(foot contacts and the foot lock).

May import: the engine's base modules (``engine.errors``, ``engine.messages``,
``engine.progress``, ``engine.atomic``, ``engine.paths``, ``engine.hashing``,
``engine.signal1d``) and nothing else of the engine.
"""
