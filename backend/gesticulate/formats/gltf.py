"""glTF 2.0 binary (.glb) of a take: the canonical skeleton or a bundled character, animated.

Decision: written here with numpy, json and struct (no glTF library at run time), so the
API serves it beside the BVH. The animation has one LINEAR sampler per bone and frame rate
of the motion (30 fps): local quaternions, plus the hips' translation. Units are metres, Y up,
+Z forward, as glTF asks.

- The canonical skeleton: its 52 joints as nodes (rest frames world-aligned, so a node's
  rotation is the motion's local quaternion as it is) and a skinned stick figure, one box per
  bone, so a viewer shows something and Blender imports an armature.
- A character (``frontend/public/avatars/<id>.glb``, see scripts/convert-avatars.mjs): its
  own file with the animation appended, retargeted as the browser does it (frontend/src/
  avatar.ts): bones mapped by name (Mixamo, Unreal mannequin, Quaternius modular), the skin's
  bind pose as the rest, bones moved under their canonical parent where the rig hangs them
  elsewhere, and per bone a rest correction ``D`` from the bind directions of its children to
  the canonical rest directions; a bone then turns to ``G_j D B`` (``G_j`` the canonical world
  rotation, ``B`` the bind frame). The vitest ``glbExport.test.ts`` checks both files against
  three.js, the character against the browser's own retarget.
"""

from __future__ import annotations

import json
import re
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from gesticulate.motion.kinematics import global_rotations
from gesticulate.motion.motion import Motion
from gesticulate.motion.rotations import matrix_to_quat, quat_continuous, quat_multiply, quat_normalize, quat_to_matrix
from gesticulate.paths import REPO_ROOT
from gesticulate.skeleton import Skeleton

Array = NDArray[np.float64]

AVATARS_DIR = REPO_ROOT / "frontend" / "public" / "avatars"
CANONICAL = "canonical"
CM = 0.01  # the skeleton's centimetres in glTF's metres
_GLB_MAGIC, _JSON_CHUNK, _BIN_CHUNK = 0x46546C67, 0x4E4F534A, 0x004E4942
_FLOAT, _USHORT, _UBYTE = 5126, 5123, 5121
_FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")
IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])
CONJUGATE = np.array([-1.0, -1.0, -1.0, 1.0])  # times a unit quaternion: its inverse


class GltfError(ValueError):
    """Not a GLB this writer can animate (a user error: the message says why)."""


def avatar_ids(directory: Path = AVATARS_DIR) -> list[str]:
    """The bundled characters a take can be exported onto, besides ``canonical``."""
    return sorted(p.stem for p in directory.glob("*.glb"))


def take_glb(motion: Motion, avatar: str = CANONICAL, directory: Path = AVATARS_DIR) -> bytes:
    """The GLB of ``motion`` on the canonical skeleton or on a bundled character (by id)."""
    if avatar == CANONICAL:
        return canonical_glb(motion)
    if avatar not in avatar_ids(directory):
        known = ", ".join([CANONICAL, *avatar_ids(directory)])
        raise GltfError(f"no character {avatar!r}: one of {known}")
    return character_glb(motion, (directory / f"{avatar}.glb").read_bytes())


# ---- writing ----------------------------------------------------------------------------


@dataclass
class _Buffers:
    """Binary data and the bufferViews / accessors that describe it."""

    data: bytearray = field(default_factory=bytearray)
    views: list[dict[str, object]] = field(default_factory=list)
    accessors: list[dict[str, object]] = field(default_factory=list)

    def add(self, array: NDArray[np.generic], kind: str, target: int | None = None, bounds: bool = False) -> int:
        component = {np.dtype(np.float32): _FLOAT, np.dtype(np.uint16): _USHORT, np.dtype(np.uint8): _UBYTE}[array.dtype]
        self.data.extend(b"\0" * (-len(self.data) % 4))
        view: dict[str, object] = {"buffer": 0, "byteOffset": len(self.data), "byteLength": array.nbytes}
        if target is not None:
            view["target"] = target
        self.data.extend(np.ascontiguousarray(array).tobytes())
        self.views.append(view)
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[kind]
        acc: dict[str, object] = {"bufferView": len(self.views) - 1, "componentType": component,
                                  "count": array.size // width, "type": kind}
        if bounds:
            flat = array.reshape(-1, width)
            acc["min"] = flat.min(axis=0).tolist()
            acc["max"] = flat.max(axis=0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _pack_glb(doc: dict[str, object], binary: bytes) -> bytes:
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (struct.pack("<III", _GLB_MAGIC, 2, total) + struct.pack("<II", len(text), _JSON_CHUNK) + text
            + struct.pack("<II", len(binary), _BIN_CHUNK) + binary)


def read_glb(data: bytes) -> tuple[dict[str, object], bytes]:
    """The JSON and the binary chunk of a GLB."""
    if len(data) < 20 or struct.unpack_from("<I", data)[0] != _GLB_MAGIC:
        raise GltfError("not a binary glTF (.glb) file")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != _JSON_CHUNK:
        raise GltfError("the GLB does not start with its JSON chunk")
    doc = json.loads(data[20:20 + length])
    at = 20 + length
    binary = b""
    if at + 8 <= len(data):
        blen, bkind = struct.unpack_from("<II", data, at)
        if bkind == _BIN_CHUNK:
            binary = data[at + 8:at + 8 + blen]
    return doc, binary


def _animation(buffers: _Buffers, fps: float, rotations: dict[int, Array], translations: dict[int, Array],
               name: str) -> dict[str, object]:
    """One LINEAR sampler per channel over frames ``i / fps``."""
    frames = len(next(iter(rotations.values())))
    times = buffers.add((np.arange(frames) / fps).astype(np.float32), "SCALAR", bounds=True)
    samplers: list[dict[str, object]] = []
    channels: list[dict[str, object]] = []
    for path, per_node in (("rotation", rotations), ("translation", translations)):
        for node, values in per_node.items():
            kind = "VEC4" if path == "rotation" else "VEC3"
            out = buffers.add(values.astype(np.float32), kind)
            samplers.append({"input": times, "output": out, "interpolation": "LINEAR"})
            channels.append({"sampler": len(samplers) - 1, "target": {"node": node, "path": path}})
    return {"name": name, "samplers": samplers, "channels": channels}


def _unit_quats(q: Array) -> Array:
    """Unit, and continuous in time (``(T, 4)``), so LINEAR interpolation never goes the long way."""
    return quat_continuous(quat_normalize(q), axis=0)


# ---- the canonical skeleton ---------------------------------------------------------------


def _stick_figure(sk: Skeleton) -> tuple[Array, NDArray[np.uint16], NDArray[np.uint16]]:
    """One box per bone (joint to first child or end site), weighted to its joint: positions (m), joints, indices."""
    rest = sk.rest_positions() * CM
    pos: list[Array] = []
    joints: list[int] = []
    index: list[int] = []
    faces = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    for j, name in enumerate(sk.names):
        tip = sk.bone_tip(j)
        a = rest[j]
        b = a + (tip * CM if tip is not None else np.array([0.0, 0.02, 0.0]))
        d = b - a
        half = 0.006 if any(f in name for f in _FINGERS) else 0.07 if name.startswith(("Spine", "Hips")) else 0.03
        helper = np.array([1.0, 0.0, 0.0]) if abs(d[1]) > 0.9 * np.linalg.norm(d) else np.array([0.0, 1.0, 0.0])
        u = np.cross(d, helper)
        u *= half / np.linalg.norm(u)
        v = np.cross(d, u)
        v *= half / np.linalg.norm(v)
        base = len(pos)
        for k in range(8):
            pos.append((b if k & 4 else a) + (u if k & 1 else -u) + (v if k & 2 else -v))
            joints.append(j)
        for f in faces:
            index.extend(base + i for i in (f[0], f[1], f[2], f[0], f[2], f[3]))
    return np.array(pos), np.array(joints, dtype=np.uint16), np.array(index, dtype=np.uint16)


def canonical_glb(motion: Motion) -> bytes:
    """The canonical skeleton as a skinned stick figure with the take's animation."""
    sk = motion.skeleton
    buffers = _Buffers()
    nodes: list[dict[str, object]] = []
    for j, name in enumerate(sk.names):
        node: dict[str, object] = {"name": name, "translation": (sk.offsets[j] * CM).tolist()}
        kids = sk.children(j)
        if kids:
            node["children"] = kids
        nodes.append(node)
    pos, joints, index = _stick_figure(sk)
    weights = np.zeros((len(joints), 4), dtype=np.float32)
    weights[:, 0] = 1.0
    joint4 = np.zeros((len(joints), 4), dtype=np.uint16)
    joint4[:, 0] = joints
    attributes = {
        "POSITION": buffers.add(pos.astype(np.float32), "VEC3", target=34962, bounds=True),
        "JOINTS_0": buffers.add(joint4, "VEC4", target=34962),
        "WEIGHTS_0": buffers.add(weights, "VEC4", target=34962),
    }
    indices = buffers.add(index, "SCALAR", target=34963)
    # Rest frames are world-aligned: a joint's inverse bind matrix is a translation by minus its rest position.
    ibm = np.tile(np.eye(4), (sk.num_joints, 1, 1))
    ibm[:, :3, 3] = -sk.rest_positions() * CM
    ibm_acc = buffers.add(ibm.transpose(0, 2, 1).astype(np.float32).reshape(-1), "MAT4")  # column-major
    nodes.append({"name": "Body", "mesh": 0, "skin": 0})
    rotations = {j: _unit_quats(motion.rotations[:, j]) for j in range(sk.num_joints)}
    translations = {0: motion.root_positions * CM}
    animation = _animation(buffers, motion.fps, rotations, translations, str(motion.meta.get("name", "take")))
    doc: dict[str, object] = {
        "asset": {"version": "2.0", "generator": "gesticulate"},
        "scene": 0,
        "scenes": [{"name": sk.name, "nodes": [0, sk.num_joints]}],
        "nodes": nodes,
        "meshes": [{"name": "Body", "primitives": [{"attributes": attributes, "indices": indices, "material": 0}]}],
        "materials": [{"name": "Bone", "pbrMetallicRoughness": {"baseColorFactor": [0.55, 0.6, 0.7, 1.0],
                                                              "metallicFactor": 0.0, "roughnessFactor": 0.6}}],
        "skins": [{"name": "Skeleton", "joints": list(range(sk.num_joints)), "inverseBindMatrices": ibm_acc, "skeleton": 0}],
        "animations": [animation],
        "buffers": [{"byteLength": len(buffers.data)}],
        "bufferViews": buffers.views,
        "accessors": buffers.accessors,
    }
    return _pack_glb(doc, bytes(buffers.data))


# ---- a character ----------------------------------------------------------------------------


def _aliases() -> dict[str, str]:
    """Unreal-mannequin and Quaternius-modular bone names ('.' and ':' dropped) -> canonical joint (as avatar.ts)."""
    m = {"pelvis": "Hips", "spine_01": "Spine", "spine_02": "Spine1", "spine_03": "Spine2", "neck_01": "Neck",
         "head": "Head", "Abdomen": "Spine", "Torso": "Spine1", "Chest": "Spine2"}
    limbs = (("clavicle", "Shoulder", "Shoulder"), ("upperarm", "UpperArm", "Arm"), ("lowerarm", "LowerArm", "ForeArm"),
             ("hand", "Wrist", "Hand"), ("thigh", "UpperLeg", "UpLeg"), ("calf", "LowerLeg", "Leg"),
             ("foot", "Foot", "Foot"), ("ball", "", "ToeBase"))
    for s, side in (("l", "Left"), ("r", "Right")):
        for unreal, modular, canon in limbs:
            m[f"{unreal}_{s}"] = f"{side}{canon}"
            if modular:
                m[f"{modular}{s.upper()}"] = f"{side}{canon}"
        for f in _FINGERS:
            for k in (1, 2, 3):
                m[f"{f.lower()}_0{k}_{s}"] = f"{side}Hand{f}{k}"
                # Modular fingers start with a metacarpal (Index1.L): the knuckle is Index2.L. Thumbs have none.
                m[f"{f}{k if f == 'Thumb' else k + 1}{s.upper()}"] = f"{side}Hand{f}{k}"
    return m


_ALIASES = _aliases()


def canonical_bone_name(name: str, canonical: set[str]) -> str | None:
    bare = re.sub(r"^mixamorig\d*[:_]?", "", name, flags=re.IGNORECASE)
    if bare in canonical:
        return bare
    alias = _ALIASES.get(re.sub(r"[.:]", "", bare))
    return alias if alias is not None and alias in canonical else None


def _node_matrix(node: dict[str, object]) -> Array:
    if "matrix" in node:
        return np.array(node["matrix"], dtype=np.float64).reshape(4, 4).T
    m = np.eye(4)
    r = quat_to_matrix(np.array(node.get("rotation", [0, 0, 0, 1]), dtype=np.float64))
    m[:3, :3] = r * np.array(node.get("scale", [1, 1, 1]), dtype=np.float64)[None, :]
    m[:3, 3] = np.array(node.get("translation", [0, 0, 0]), dtype=np.float64)
    return m


def _decompose(m: Array) -> tuple[Array, Array, Array]:
    scale = np.linalg.norm(m[:3, :3], axis=0)
    return m[:3, 3].copy(), matrix_to_quat(m[:3, :3] / scale[None, :]), scale


def _align(a1: Array, b1: Array, a2: Array | None, b2: Array | None) -> Array:
    """Rotation matrix taking a1 onto b1 and the plane (a1, a2) onto (b1, b2) (avatar.ts alignRotation)."""
    def frame(u: Array, v: Array) -> Array | None:
        e3 = np.cross(u, v)
        if np.dot(e3, e3) < 1e-8 * np.dot(u, u) * np.dot(v, v):
            return None
        e1 = u / np.linalg.norm(u)
        e3 /= np.linalg.norm(e3)
        return np.stack([e1, np.cross(e3, e1), e3], axis=1)

    fa = frame(a1, a2) if a2 is not None else None
    fb = frame(b1, b2) if b2 is not None else None
    if fa is not None and fb is not None:
        return fb @ fa.T
    u, v = a1 / np.linalg.norm(a1), b1 / np.linalg.norm(b1)
    c = float(np.dot(u, v))
    axis = np.cross(u, v)
    if np.linalg.norm(axis) < 1e-12:
        return np.eye(3) if c > 0 else quat_to_matrix(np.array([*np.cross(u, [1, 0, 0] if abs(u[0]) < 0.9 else [0, 1, 0]), 0.0]))
    return quat_to_matrix(quat_normalize(np.array([*axis, 1.0 + c])))


def _frame_children(sk: Skeleton, j: int) -> list[int]:
    kids = sk.children(j)
    main = next((k for k in kids if sk.names[k].endswith("HandMiddle1")), kids[0] if kids else None)
    return [] if main is None else [main, *(k for k in kids if k != main)]


def _lateral_pair(sk: Skeleton, j: int) -> tuple[int, int] | None:
    kids = sk.children(j)

    def find(pattern: str) -> int | None:
        return next((k for k in kids if re.search(pattern, sk.names[k])), None)

    left, right = find(r"^Left(UpLeg|Shoulder)$"), find(r"^Right(UpLeg|Shoulder)$")
    if left is not None and right is not None:
        return left, right
    index, pinky = find(r"HandIndex1$"), find(r"HandPinky1$")
    return (index, pinky) if index is not None and pinky is not None else None


def character_glb(motion: Motion, glb: bytes) -> bytes:
    """A rigged character (its GLB bytes) with the take's animation appended, retargeted by joint name."""
    doc, binary = read_glb(glb)
    rig = _Rig.read(doc, binary, motion.skeleton)
    rig.reparent()
    rig.set_bind_locals()
    rotations, hip_local = rig.animate(motion)
    views: list[dict[str, object]] = doc["bufferViews"]  # type: ignore[assignment]
    accessors: list[dict[str, object]] = doc["accessors"]  # type: ignore[assignment]
    buffers = _Buffers(data=bytearray(binary), views=views, accessors=accessors)
    doc["animations"] = [_animation(buffers, motion.fps, rotations, {rig.hips: hip_local}, str(motion.meta.get("name", "take")))]
    buffer0: dict[str, object] = doc["buffers"][0]  # type: ignore[index]
    buffer0["byteLength"] = len(buffers.data)
    return _pack_glb(doc, bytes(buffers.data))


@dataclass
class _Rig:
    """A character's node tree at its bind pose, and which of its bones are which canonical joints."""

    doc: dict[str, object]
    sk: Skeleton
    nodes: list[dict[str, object]]
    parent: list[int]
    world: list[Array]  # each node's world matrix at the bind pose
    skin_joints: set[int]
    by_joint: dict[int, int]  # canonical joint -> node
    joint_of: dict[int, int] = field(init=False)  # node -> canonical joint

    def __post_init__(self) -> None:
        self.joint_of = {i: j for j, i in self.by_joint.items()}

    @property
    def hips(self) -> int:
        return self.by_joint[0]

    @classmethod
    def read(cls, doc: dict[str, object], binary: bytes, sk: Skeleton) -> _Rig:
        nodes: list[dict[str, object]] = doc.get("nodes", [])  # type: ignore[assignment]
        skins: list[dict[str, object]] = doc.get("skins", [])  # type: ignore[assignment]
        if not skins:
            raise GltfError("the model has no skin (a rigged character is needed)")
        parent = [-1] * len(nodes)
        for i, n in enumerate(nodes):
            for c in n.get("children", []):  # type: ignore[attr-defined]
                parent[c] = i

        def node_world(i: int) -> Array:
            m = _node_matrix(nodes[i])
            return m if parent[i] < 0 else node_world(parent[i]) @ m

        # World matrices: the nodes' own, then every skin joint at its bind pose (inverse bind matrix inverted).
        world = [node_world(i) for i in range(len(nodes))]
        skin = skins[0]
        skin_joints: list[int] = skin["joints"]  # type: ignore[assignment]
        for k, m in zip(skin_joints, _inverse_bind_matrices(doc, binary, skin), strict=True):
            world[k] = np.asarray(np.linalg.inv(m), dtype=np.float64)
        names = set(sk.names)
        by_joint: dict[int, int] = {}
        for i, n in enumerate(nodes):
            joint_name = canonical_bone_name(str(n.get("name", "")), names)
            if joint_name is not None and sk.index(joint_name) not in by_joint:
                by_joint[sk.index(joint_name)] = i
        if 0 not in by_joint:
            raise GltfError("the model has no hips bone (Mixamo, Unreal-mannequin or Quaternius names expected)")
        return cls(doc, sk, nodes, parent, world, set(skin_joints), by_joint)

    def ancestors(self, i: int) -> set[int]:
        out: set[int] = set()
        while self.parent[i] >= 0:
            i = self.parent[i]
            out.add(i)
        return out

    def reparent(self) -> None:
        """Bones under their canonical parent (Quaternius: feet off the root, legs off the body)."""
        for j, i in sorted(self.by_joint.items()):
            p = self.sk.parents[j]
            if p < 0 or p not in self.by_joint or self.by_joint[p] in self.ancestors(i):
                continue
            old, new = self.parent[i], self.by_joint[p]
            if old >= 0:
                self.nodes[old]["children"] = [c for c in self.nodes[old]["children"] if c != i]  # type: ignore[attr-defined]
            else:
                for scene in self.doc.get("scenes", []):  # type: ignore[attr-defined]
                    scene["nodes"] = [c for c in scene.get("nodes", []) if c != i]
            self.nodes[new]["children"] = [*self.nodes[new].get("children", []), i]  # type: ignore[misc]
            self.parent[i] = new

    def set_bind_locals(self) -> None:
        """Every joint's local transform = its bind pose under its (new) parent."""
        for i in sorted(self.skin_joints | set(self.joint_of)):
            local = self.world[i] if self.parent[i] < 0 else np.linalg.inv(self.world[self.parent[i]]) @ self.world[i]
            t, q, s = _decompose(local)
            self.nodes[i].pop("matrix", None)
            self.nodes[i].update(translation=t.tolist(), rotation=q.tolist(), scale=s.tolist())

    def order(self) -> list[int]:
        """The rig's bones from the hips, parents before children (the order the rest corrections need)."""
        out: list[int] = []

        def walk(i: int) -> None:
            out.append(i)
            for c in self.nodes[i].get("children", []):  # type: ignore[attr-defined]
                if c in self.skin_joints or c in self.joint_of:
                    walk(c)

        walk(self.hips)
        return out

    def rest_frames(self, order: list[int]) -> dict[int, Array]:
        """T_b per mapped bone: its world frame in the canonical T-pose, as a quaternion (rest correction D times bind)."""
        sk = self.sk
        pos = {i: self.world[i][:3, 3] for i in range(len(self.nodes))}
        bind_rot = {i: _decompose(self.world[i])[1] for i in range(len(self.nodes))}
        rest: dict[int, Array] = {}
        for i in order:
            if i not in self.joint_of:
                continue
            j = self.joint_of[i]
            pairs = self._direction_pairs(i, j, pos)
            if pairs:
                a1, b1 = pairs[0]
                a2, b2 = pairs[1] if len(pairs) > 1 else (None, None)
                d = matrix_to_quat(_align(a1, b1, a2, b2))
            else:
                # Nothing to measure: keep the parent's correction D_p = T_p B_p^-1.
                p_node = next((k for k, jj in self.joint_of.items() if jj == sk.parents[j] and k in rest), None)
                d = IDENTITY if p_node is None else quat_multiply(rest[p_node], bind_rot[p_node] * CONJUGATE)
            rest[i] = quat_multiply(d, bind_rot[i])
        return rest

    def _direction_pairs(self, i: int, j: int, pos: dict[int, Array]) -> list[tuple[Array, Array]]:
        """(rig direction, canonical direction) pairs that fix bone ``i``'s frame: its children, a side axis, an end site."""
        sk, by_joint = self.sk, self.by_joint
        pairs: list[tuple[Array, Array]] = []
        for c in _frame_children(sk, j):
            if c in by_joint:
                a = pos[by_joint[c]] - pos[i]
                if np.dot(a, a) > 1e-12:
                    pairs.append((a, sk.offsets[c]))
            if len(pairs) == 2:
                break
        lateral = _lateral_pair(sk, j)
        if len(pairs) == 2 and lateral is not None and lateral[0] in by_joint and lateral[1] in by_joint:
            pairs[1] = (pos[by_joint[lateral[0]]] - pos[by_joint[lateral[1]]], sk.offsets[lateral[0]] - sk.offsets[lateral[1]])
        if not pairs and j in sk.end_sites:
            kids: list[int] = self.nodes[i].get("children", [])  # type: ignore[assignment]
            end = next((c for c in kids if np.linalg.norm(pos[c] - pos[i]) > 0), None)
            if end is not None:
                pairs.append((pos[end] - pos[i], sk.end_sites[j]))
        return pairs

    def animate(self, motion: Motion) -> tuple[dict[int, Array], Array]:
        """Per-node local rotations (T, 4) and the hips' local translation (T, 3) for ``motion``.

        Mapped bones turn to ``G_j T_b`` in the world; the others keep their bind pose under their parent.
        """
        order = self.order()
        rest = self.rest_frames(order)
        glob = global_rotations(self.sk, motion.rotations)  # (T, J, 4)
        frames = motion.num_frames
        hips, parent = self.hips, self.parent
        top = _decompose(self.world[parent[hips]])[1] if parent[hips] >= 0 else IDENTITY
        world_q: dict[int, Array] = {}
        rotations: dict[int, Array] = {}
        for i in order:
            pw = world_q[parent[i]] if parent[i] in world_q else np.broadcast_to(top, (frames, 4))
            local_bind = np.array(self.nodes[i]["rotation"], dtype=np.float64)
            w = quat_multiply(glob[:, self.joint_of[i]], rest[i]) if i in self.joint_of else quat_multiply(pw, local_bind)
            world_q[i] = w
            rotations[i] = _unit_quats(quat_multiply(pw * CONJUGATE, w))
        # Hips: the canonical root's displacement from rest, scaled to the model's hips height.
        hips_pos = self.world[hips][:3, 3]
        scale = self.sk.offsets[0][1] / hips_pos[1]  # cm per model unit
        hip_world = (motion.root_positions - self.sk.offsets[0]) / scale + hips_pos
        parent_world = self.world[parent[hips]] if parent[hips] >= 0 else np.eye(4)
        hip_local = (np.linalg.inv(parent_world) @ np.c_[hip_world, np.ones(frames)].T).T[:, :3]
        return rotations, hip_local


def _inverse_bind_matrices(doc: dict[str, object], binary: bytes, skin: dict[str, object]) -> Array:
    """(J, 4, 4) row-major inverse bind matrices of a skin."""
    accessors: list[dict[str, object]] = doc["accessors"]  # type: ignore[assignment]
    views: list[dict[str, object]] = doc["bufferViews"]  # type: ignore[assignment]
    acc = accessors[int(skin["inverseBindMatrices"])]  # type: ignore[call-overload]
    view = views[int(acc["bufferView"])]  # type: ignore[call-overload]
    start = int(view.get("byteOffset", 0)) + int(acc.get("byteOffset", 0))  # type: ignore[call-overload]
    ibm = np.frombuffer(binary, dtype="<f4", count=16 * int(acc["count"]), offset=start)  # type: ignore[call-overload]
    return ibm.reshape(-1, 4, 4).transpose(0, 2, 1).astype(np.float64)
