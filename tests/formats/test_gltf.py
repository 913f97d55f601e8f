"""The GLB writer: structure, the animation read back by a small glTF evaluator, characters, errors.

three.js (GLTFLoader) and gltf-validator check the same files in frontend/test/glbExport.test.ts.
"""

import json
import struct

import numpy as np
import pytest

from gesticulate.formats.gltf import (
    AVATARS_DIR,
    CANONICAL,
    GltfError,
    avatar_ids,
    canonical_bone_name,
    read_glb,
    take_glb,
)
from gesticulate.motion.kinematics import forward_kinematics
from gesticulate.motion.rotations import quat_multiply, quat_rotate
from tests.conftest import smooth_motion

_DTYPES = {5126: "<f4", 5123: "<u2", 5121: "u1"}
_WIDTH = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}


def accessor(doc, binary, index):
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    width = _WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = np.frombuffer(binary, dtype=_DTYPES[acc["componentType"]], count=acc["count"] * width, offset=start)
    return data.reshape(acc["count"], width).astype(np.float64)


def animated_world_positions(doc, binary, frame):
    """World positions (m) of every node at `frame`: the animation's values where it has a channel, else the node's TRS."""
    nodes = doc["nodes"]
    trs = [(np.array(n.get("translation", [0, 0, 0]), float), np.array(n.get("rotation", [0, 0, 0, 1]), float)) for n in nodes]
    for ch in doc["animations"][0]["channels"]:
        out = accessor(doc, binary, doc["animations"][0]["samplers"][ch["sampler"]]["output"])[frame]
        t, r = trs[ch["target"]["node"]]
        trs[ch["target"]["node"]] = (out, r) if ch["target"]["path"] == "translation" else (t, out)
    parent = [-1] * len(nodes)
    for i, n in enumerate(nodes):
        for c in n.get("children", []):
            parent[c] = i
    pos, rot = {}, {}

    def world(i):
        if i not in pos:
            t, r = trs[i]
            if parent[i] < 0:
                pos[i], rot[i] = t, r
            else:
                pp, pr = world(parent[i])
                pos[i], rot[i] = pp + quat_rotate(pr, t), quat_multiply(pr, r)
        return pos[i], rot[i]

    return {n.get("name", str(i)): world(i)[0] for i, n in enumerate(nodes)}


@pytest.fixture(scope="module")
def motion(skeleton):
    return smooth_motion(skeleton, frames=45)


def test_canonical_glb_is_a_glb_with_an_animation_per_joint(motion):
    data = take_glb(motion)
    magic, version, length = struct.unpack_from("<III", data)
    assert (magic, version, length) == (0x46546C67, 2, len(data))
    doc, binary = read_glb(data)
    anim = doc["animations"][0]
    paths = [(c["target"]["node"], c["target"]["path"]) for c in anim["channels"]]
    j = motion.skeleton.num_joints
    assert sorted(paths) == sorted([(i, "rotation") for i in range(j)] + [(0, "translation")])
    times = accessor(doc, binary, anim["samplers"][0]["input"])[:, 0]
    np.testing.assert_allclose(times, np.arange(45) / 30.0, atol=1e-6)  # 30 fps
    assert all(s["interpolation"] == "LINEAR" for s in anim["samplers"])
    assert [n["name"] for n in doc["nodes"][:j]] == list(motion.skeleton.names)
    assert len(doc["skins"][0]["joints"]) == j


def test_canonical_glb_joints_are_where_the_motion_puts_them(motion):
    doc, binary = read_glb(take_glb(motion))
    pos, _ = forward_kinematics(motion.skeleton, motion.rotations, motion.root_positions)
    worst = 0.0
    for frame in (0, 17, 44):
        got = animated_world_positions(doc, binary, frame)
        for j, name in enumerate(motion.skeleton.names):
            worst = max(worst, float(np.linalg.norm(got[name] * 100 - pos[frame, j])))
    assert worst < 0.5  # cm (float32 storage: ~1e-4)


def test_quaternions_are_unit_and_continuous(motion):
    flipped = motion.rotations.copy()
    flipped[1::2] *= -1  # same rotations, alternating signs
    m = type(motion)(motion.skeleton, motion.fps, motion.root_positions, flipped)
    doc, binary = read_glb(take_glb(m))
    for s in doc["animations"][0]["samplers"]:
        q = accessor(doc, binary, s["output"])
        if q.shape[1] == 4:
            np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1, atol=1e-6)
            assert (np.sum(q[1:] * q[:-1], axis=1) > 0).all()


def test_bone_names_of_other_rigs(skeleton):
    names = set(skeleton.names)
    assert canonical_bone_name("mixamorig:LeftHandIndex2", names) == "LeftHandIndex2"
    assert canonical_bone_name("upperarm_l", names) == "LeftArm"
    assert canonical_bone_name("index_03_r", names) == "RightHandIndex3"
    assert canonical_bone_name("Index2.L", names) == "LeftHandIndex1"  # the modular rig's metacarpal is Index1.L
    assert canonical_bone_name("Index1L", names) is None
    assert canonical_bone_name("Thumb1.R", names) == "RightHandThumb1"
    assert canonical_bone_name("Wrist.L", names) == "LeftHand"
    assert canonical_bone_name("pelvis", names) == "Hips"
    assert canonical_bone_name("PT.L", names) is None


@pytest.mark.skipif(not avatar_ids(), reason="no bundled characters")
@pytest.mark.parametrize("avatar", avatar_ids())
def test_character_glb_animates_the_characters_bones(motion, avatar):
    data = take_glb(motion, avatar)
    doc, binary = read_glb(data)
    source, _ = read_glb((AVATARS_DIR / f"{avatar}.glb").read_bytes())
    assert len(doc["nodes"]) == len(source["nodes"])  # the character itself, animation added
    anim = doc["animations"][0]
    targets = {doc["nodes"][c["target"]["node"]]["name"] for c in anim["channels"]}
    names = set(motion.skeleton.names)
    mapped = {canonical_bone_name(n, names) for n in targets} - {None}
    assert {"Hips", "LeftHand", "RightHandIndex3", "LeftHandThumb3", "RightFoot"} <= mapped
    # Feet under the lower legs (the modular rigs hang them off the root for IK).
    got = animated_world_positions(doc, binary, 20)
    by_canonical = {canonical_bone_name(n, names): p for n, p in got.items()}
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    foot = next(i for i, n in enumerate(doc["nodes"]) if canonical_bone_name(n.get("name", ""), names) == "LeftFoot")
    assert canonical_bone_name(doc["nodes"][parent[foot]]["name"], names) == "LeftLeg"
    # The character stands where the motion stands: hips height scaled, feet near the floor.
    assert 0.5 < by_canonical["Hips"][1] < 1.2
    assert by_canonical["LeftFoot"][1] < 0.3


def test_unknown_character_and_bad_files_are_refused(motion):
    with pytest.raises(GltfError, match="no character 'nobody'"):
        take_glb(motion, "nobody")
    with pytest.raises(GltfError, match="not a binary glTF"):
        read_glb(b"not a glb at all")
    assert take_glb(motion, CANONICAL) == take_glb(motion)


def test_doc_is_json_with_a_buffer_as_long_as_the_binary(motion):
    data = take_glb(motion)
    doc, binary = read_glb(data)
    assert doc["buffers"][0]["byteLength"] <= len(binary)
    json.dumps(doc)
