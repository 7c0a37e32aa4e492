"""The VRMA bone table with the lower legs swapped left/right: an avatar's knees bend the other leg."""
from _mutant import Mutant, main

MUTANT = Mutant(
    name="vrma_lower_legs_swapped",
    why="VRM_BONE maps LeftLeg to rightLowerLeg and RightLeg to leftLowerLeg",
    file="engine/formats/vrma.py",
    old='"LeftLeg": "leftLowerLeg", "LeftFoot": "leftFoot", "LeftToeBase": "leftToes",\n'
        '    "RightUpLeg": "rightUpperLeg", "RightLeg": "rightLowerLeg",',
    new='"LeftLeg": "rightLowerLeg", "LeftFoot": "leftFoot", "LeftToeBase": "leftToes",\n'
        '    "RightUpLeg": "rightUpperLeg", "RightLeg": "leftLowerLeg",',
    tests=["tests/test_export_gltf.py::test_every_vrma_bone_hangs_from_its_vrm_parent_and_left_is_at_plus_x",
           "tests/test_export_gltf.py::test_a_bend_of_one_joint_plays_on_its_vrm_bone"],
)

if __name__ == "__main__":
    main(MUTANT)
