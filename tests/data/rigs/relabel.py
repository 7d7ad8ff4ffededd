"""Write the rig test files of this folder: the first 40 frames of CMU 12_01 (../bvh/) with its
31 joints renamed after the published joint names of other rig families (see README.md).

Run from the repository root: ``python tests/data/rigs/relabel.py``. Only names change (and the
frame count); offsets, channels and motion values are the capture's, byte for byte.
"""

import re
from pathlib import Path

HERE = Path(__file__).parent
SOURCE = HERE.parent / "bvh" / "cmu_12_01_walk.bvh"
FRAMES = 40
CMU = ["Hips", "LHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase", "RHipJoint",
       "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "LowerBack", "Spine", "Spine1",
       "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
       "LeftFingerBase", "LeftHandIndex1", "LThumb", "RightShoulder", "RightArm",
       "RightForeArm", "RightHand", "RightFingerBase", "RightHandIndex1", "RThumb"]


def sided(fmt_l, fmt_r, names):
    return [fmt_l.format(n) for n in names] + [fmt_r.format(n) for n in names]


RIGS = {
    # Mixamo: mixamorig: namespace
    "mixamo": ["mixamorig:" + n for n in (
        "Hips", "LeftHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase",
        "RightHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToeBase", "Spine",
        "Spine1", "Spine2", "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm", "LeftForeArm",
        "LeftHand", "LeftHandMiddle1", "LeftHandMiddle2", "LeftHandThumb1", "RightShoulder",
        "RightArm", "RightForeArm", "RightHand", "RightHandMiddle1", "RightHandMiddle2",
        "RightHandThumb1")],
    # Blender Rigify deform bones
    "rigify": ["DEF-spine", "DEF-pelvis.L", "DEF-thigh.L", "DEF-shin.L", "DEF-foot.L",
               "DEF-toe.L", "DEF-pelvis.R", "DEF-thigh.R", "DEF-shin.R", "DEF-foot.R",
               "DEF-toe.R", "DEF-spine.001", "DEF-spine.002", "DEF-spine.003", "DEF-spine.004",
               "DEF-spine.005", "DEF-spine.006", "DEF-shoulder.L", "DEF-upper_arm.L",
               "DEF-forearm.L", "DEF-hand.L", "DEF-palm.02.L", "DEF-f_middle.01.L",
               "DEF-thumb.01.L", "DEF-shoulder.R", "DEF-upper_arm.R", "DEF-forearm.R",
               "DEF-hand.R", "DEF-palm.02.R", "DEF-f_middle.01.R", "DEF-thumb.01.R"],
    # Unreal Engine mannequin
    "unreal": ["pelvis", "hip_socket_l", "thigh_l", "calf_l", "foot_l", "ball_l",
               "hip_socket_r", "thigh_r", "calf_r", "foot_r", "ball_r", "spine_01", "spine_02",
               "spine_03", "neck_01", "neck_02", "head", "clavicle_l", "upperarm_l",
               "lowerarm_l", "hand_l", "middle_metacarpal_l", "middle_01_l", "thumb_01_l",
               "clavicle_r", "upperarm_r", "lowerarm_r", "hand_r", "middle_metacarpal_r",
               "middle_01_r", "thumb_01_r"],
    # Ubisoft LAFAN1
    "lafan1": ["Hips", "LeftHipJoint", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe",
               "RightHipJoint", "RightUpLeg", "RightLeg", "RightFoot", "RightToe", "Spine",
               "Spine1", "Spine2", "Neck", "Neck1", "Head", "LeftShoulder", "LeftArm",
               "LeftForeArm", "LeftHand", "LeftHandBase", "LeftHandEnd", "LeftThumb",
               "RightShoulder", "RightArm", "RightForeArm", "RightHand", "RightHandBase",
               "RightHandEnd", "RightThumb"],
    # Bandai-Namco research motion dataset style (joint_ prefix, _L/_R sides)
    "bandai": ["joint_Hips", "joint_HipJoint_L", "joint_UpperLeg_L", "joint_LowerLeg_L",
               "joint_Foot_L", "joint_Toes_L", "joint_HipJoint_R", "joint_UpperLeg_R",
               "joint_LowerLeg_R", "joint_Foot_R", "joint_Toes_R", "joint_Spine",
               "joint_Chest", "joint_UpperChest", "joint_Neck", "joint_Neck2", "joint_Head",
               "joint_Shoulder_L", "joint_UpperArm_L", "joint_LowerArm_L", "joint_Hand_L",
               "joint_HandBase_L", "joint_HandMiddle_L", "joint_Thumb_L", "joint_Shoulder_R",
               "joint_UpperArm_R", "joint_LowerArm_R", "joint_Hand_R", "joint_HandBase_R",
               "joint_HandMiddle_R", "joint_Thumb_R"],
    # SMPL / SMPL-X joint names
    "smpl": ["pelvis", "left_hip_socket", "left_hip", "left_knee", "left_ankle", "left_foot",
             "right_hip_socket", "right_hip", "right_knee", "right_ankle", "right_foot",
             "spine1", "spine2", "spine3", "neck", "neck2", "head", "left_collar",
             "left_shoulder", "left_elbow", "left_wrist", "left_hand", "left_middle1",
             "left_thumb1", "right_collar", "right_shoulder", "right_elbow", "right_wrist",
             "right_hand", "right_middle1", "right_thumb1"],
    # VRM humanoid bones (camelCase, side as a word prefix)
    "vrm": ["hips", "leftHipJoint", "leftUpperLeg", "leftLowerLeg", "leftFoot", "leftToes",
            "rightHipJoint", "rightUpperLeg", "rightLowerLeg", "rightFoot", "rightToes", "spine",
            "chest", "upperChest", "neck", "neckUpper", "head", "leftShoulder", "leftUpperArm",
            "leftLowerArm", "leftHand", "leftMiddleMetacarpal", "leftMiddleProximal",
            "leftThumbProximal", "rightShoulder", "rightUpperArm", "rightLowerArm", "rightHand",
            "rightMiddleMetacarpal", "rightMiddleProximal", "rightThumbProximal"],
}


def main():
    text = SOURCE.read_bytes().decode("ascii").replace("\r\n", "\n")
    head, motion = text.split("MOTION\n", 1)
    lines = motion.split("\n")
    frames = lines[2:2 + FRAMES]
    for rig, names in RIGS.items():
        assert len(names) == len(CMU), rig
        table = dict(zip(CMU, names, strict=True))
        out = re.sub(r"^(\s*(?:ROOT|JOINT)\s+)(\S+)", lambda m, t=table: m.group(1) + t[m.group(2)],
                     head, flags=re.M)
        body = f"MOTION\nFrames: {FRAMES}\n{lines[1]}\n" + "\n".join(frames) + "\n"
        (HERE / f"{rig}_walk.bvh").write_text(out + body)


if __name__ == "__main__":
    main()
