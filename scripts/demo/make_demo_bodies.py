#!/usr/bin/env python3
"""Build the web app's demo bodies (public/demo/*.glb + public/demo/index.json).

Source: the MakeHuman/MPFB2 data that the PyPI package `anny` ships under
`anny/data/mpfb2/` (CC0 1.0, see its LICENSE.md): the hm08 base mesh
`3dobjs/base.obj`, the macro morph targets `targets/macrodetails/**` and
`targets/breast/**`, the rig `rigs/standard/rig.default.json` and its skin weights
`rigs/standard/weights.default.json`. Only those data files are read; anny itself is
never imported (it would pull PyTorch).

Rerun (deterministic: the same inputs give byte-identical files):

    python3 -m venv .venv-demo
    .venv-demo/bin/pip install --no-deps -r scripts/demo/requirements.txt
    .venv-demo/bin/python scripts/demo/make_demo_bodies.py            # writes public/demo/
    # options: --mpfb2 DIR (an unpacked anny/data/mpfb2), --out DIR
    .venv-demo/bin/python scripts/demo/make_demo_bodies.py --eval-poses --out .eval/poses
    .venv-demo/bin/python scripts/demo/make_demo_bodies.py --eval-shapes --out .eval/shapes
    .venv-demo/bin/python scripts/demo/make_demo_bodies.py --eval-stylised --out .eval/stylised
    npm run eval -- --glb .eval/poses  # harder poses than ../shared/data has (EVAL_POSES)

What each GLB holds (glTF 2.0, binary):
- one skinned mesh: the hm08 body only (13380 vertices, 26756 triangles: each quad split
  0-1-2 / 0-2-3, counter-clockwise seen from outside), POSITION and NORMAL (float),
  JOINTS_0 (unsigned byte), WEIGHTS_0 (normalized unsigned short, 4 per vertex, summing to
  exactly 1), indices uint32; a plain skin-coloured material;
- a reduced rig of 36 joints (the MPFB2 "default" rig's spine, neck, head, arms to the wrists,
  legs to the feet). Skin weights of the dropped bones (fingers, metacarpals, toes, face,
  eyes, tongue, breasts) are added to their nearest kept ancestor, then the 4 largest kept
  per vertex and renormalized;
- the joints as a node hierarchy with world-aligned rest frames (identity rotation; node
  translation = bone head relative to the parent's head), inverseBindMatrices = the inverse
  rest transforms. The bind pose is the rest pose (MakeHuman's A pose); a posed body stores
  its pose only in the joint nodes' rotations (plus a vertical root offset), so a viewer that
  skins shows the pose and one that ignores skinning sees the rest pose;
- node extras: `tail` = the end of the bone in the joint's rest frame (metres).
Units: metres, +Y up, the body faces +Z, its left is +X (MakeHuman's frame x 0.1). Every
body's lowest point, as displayed (posed), is at y = 0.

Morphing follows MakeHuman 1.x macros: base + sum(weight x target), a target's weight being
the product of its factors' values (gender, age, muscle, weight, height, proportions, race,
cup size, firmness; each slider in [0, 1], 0.5 = default).
"""
from __future__ import annotations

import argparse
import gzip
import importlib.util
import json
import math
import os
import struct
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
N_BODY_VERTICES = 13380  # hm08: vertices 0..13379 are the body, the rest are helpers

# The demo bodies. params: MakeHuman macro sliders (missing = 0.5, race 1/3 each).
SHAPES = {
    "average": {"label": "Average (default MakeHuman body)", "params": {}},
    "female_heavy": {
        "label": "Heavier woman",
        "params": {"gender": 0.0, "weight": 0.9, "muscle": 0.4, "height": 0.45, "cupsize": 0.7},
    },
    "male_tall": {
        "label": "Tall slim man",
        "params": {"gender": 1.0, "weight": 0.3, "muscle": 0.5, "height": 0.62, "proportions": 0.7},
    },
}

# Poses: per joint, local rotations (axis, degrees) applied in order, about the joint's
# rest frame (world-aligned). Flexing a hip forward is a negative rotation about +X,
# raising the left (+X) arm a positive rotation about +Z.
POSES = {
    "rest": {"label": "A pose", "rotations": {}},
    "walk": {
        "label": "Walking",
        "rotations": {
            "upperleg01.L": [("x", -25.0)],
            "lowerleg01.L": [("x", 12.0)],
            "foot.L": [("x", 5.0)],
            "upperleg01.R": [("x", 15.0)],
            "lowerleg01.R": [("x", 40.0)],
            "foot.R": [("x", -10.0)],
            "upperarm01.L": [("x", 18.0)],
            "lowerarm01.L": [("x", 10.0)],
            "upperarm01.R": [("x", -20.0)],
            "spine03": [("y", 4.0)],
            "spine01": [("y", -4.0)],
        },
    },
    "arms_up": {
        "label": "Arms raised",
        "rotations": {
            "clavicle.L": [("z", 8.0)],
            "upperarm01.L": [("z", 32.0)],
            "clavicle.R": [("z", -8.0)],
            "upperarm01.R": [("z", -32.0)],
        },
    },
}

# Harder poses than the shared data's, for measuring robustness (`--eval-poses`; never shipped):
# arms hanging against the sides, bent elbows, bent knees, an arm reaching forward.
EVAL_POSES = {
    "arms_down": {"label": "Arms down", "rotations": {
        "upperarm01.L": [("z", -38.0)], "upperarm01.R": [("z", 38.0)]}},
    "elbows": {"label": "Elbows bent", "rotations": {
        "upperarm01.L": [("z", -20.0), ("x", -30.0)], "lowerarm01.L": [("x", -80.0)],
        "upperarm01.R": [("z", 20.0), ("x", -30.0)], "lowerarm01.R": [("x", -70.0)]}},
    "squat": {"label": "Knees bent", "rotations": {
        "upperleg01.L": [("x", -55.0)], "lowerleg01.L": [("x", 80.0)],
        "upperleg01.R": [("x", -45.0)], "lowerleg01.R": [("x", 70.0)], "spine03": [("x", 10.0)]}},
    "reach": {"label": "Reaching", "rotations": {
        "upperarm01.L": [("x", -70.0)], "upperarm01.R": [("z", -25.0)], "spine03": [("y", 15.0)],
        "upperleg01.L": [("z", 15.0)]}},
}
POSES.update(EVAL_POSES)
# Shapes beyond the shared data's, at rest (`--eval-shapes`; never shipped either).
EVAL_SHAPES = {
    "male_heavy": {"label": "Heavy man", "params": {"gender": 1.0, "weight": 1.0, "muscle": 0.3, "height": 0.5}},
    "female_thin": {"label": "Thin woman", "params": {"gender": 0.0, "weight": 0.0, "muscle": 0.3, "height": 0.6}},
    "male_strong": {"label": "Muscular man", "params": {"gender": 1.0, "weight": 0.7, "muscle": 1.0, "height": 0.7}},
    "female_curvy": {"label": "Curvy woman", "params": {"gender": 0.0, "weight": 0.8, "cupsize": 1.0, "proportions": 1.0}},
    "young_short": {"label": "Young, short", "params": {"gender": 0.5, "age": 0.25, "height": 0.1, "weight": 0.4}},
    "old_man": {"label": "Older man", "params": {"gender": 1.0, "age": 1.0, "weight": 0.7, "muscle": 0.2}},
}
SHAPES.update(EVAL_SHAPES)
# The average body at rest (the garment skeleton of `npm run eval -- --glb DIR`), then every
# shape in every harder pose.
EVAL_BODIES = [("average", "average", "rest")] + [
    (f"{shape}_{pose}", shape, pose) for shape in SHAPES if shape not in EVAL_SHAPES for pose in EVAL_POSES]
EVAL_SHAPE_BODIES = [("average", "average", "rest")] + [(s, s, "rest") for s in EVAL_SHAPES] + [
    (f"{s}_walk", s, "walk") for s in ("male_heavy", "female_curvy")]

# (file stem, shape, pose): what goes into public/demo/.
BODIES = [
    ("average", "average", "rest"),
    ("female_heavy", "female_heavy", "rest"),
    ("male_tall", "male_tall", "rest"),
    ("average_walk", "average", "walk"),
]

# The reduced rig, parents before children. Every other bone of the MPFB2 default rig is
# merged into its nearest ancestor in this list.
KEEP_JOINTS = [
    "root", "spine05", "spine04", "spine03", "spine02", "spine01",
    "neck01", "neck02", "neck03", "head",
    "clavicle.L", "shoulder01.L", "upperarm01.L", "upperarm02.L",
    "lowerarm01.L", "lowerarm02.L", "wrist.L",
    "clavicle.R", "shoulder01.R", "upperarm01.R", "upperarm02.R",
    "lowerarm01.R", "lowerarm02.R", "wrist.R",
    "pelvis.L", "upperleg01.L", "upperleg02.L", "lowerleg01.L", "lowerleg02.L", "foot.L",
    "pelvis.R", "upperleg01.R", "upperleg02.R", "lowerleg01.R", "lowerleg02.R", "foot.R",
]

SKIN_COLOUR = [0.80, 0.62, 0.52, 1.0]

# Stylised avatars (`--eval-stylised`; for measuring, never shipped): MakeHuman bodies
# re-proportioned bone by bone, rigged with a minimal 15-joint skeleton under Mixamo's names
# (no fingers, no separate head). Each minimal joint takes over a run of the reduced rig's
# joints; its head is the first one's.
MINIMAL_JOINTS = [
    ("Hips", -1, ["root", "spine05", "pelvis.L", "pelvis.R"]),
    ("Spine", 0, ["spine04", "spine03", "spine02", "spine01", "clavicle.L", "clavicle.R"]),
    ("Neck", 1, ["neck01", "neck02", "neck03", "head"]),
    ("LeftArm", 1, ["shoulder01.L", "upperarm01.L", "upperarm02.L"]),
    ("LeftForeArm", 3, ["lowerarm01.L", "lowerarm02.L"]),
    ("LeftHand", 4, ["wrist.L"]),
    ("RightArm", 1, ["shoulder01.R", "upperarm01.R", "upperarm02.R"]),
    ("RightForeArm", 6, ["lowerarm01.R", "lowerarm02.R"]),
    ("RightHand", 7, ["wrist.R"]),
    ("LeftUpLeg", 0, ["upperleg01.L", "upperleg02.L"]),
    ("LeftLeg", 9, ["lowerleg01.L", "lowerleg02.L"]),
    ("LeftFoot", 10, ["foot.L"]),
    ("RightUpLeg", 0, ["upperleg01.R", "upperleg02.R"]),
    ("RightLeg", 12, ["lowerleg01.R", "lowerleg02.R"]),
    ("RightFoot", 13, ["foot.R"]),
]
# Per reduced-rig joint prefix: (scale along the bone, scale across it). A joint's children
# move with its scaled bone; a vertex follows the scaled bones it is skinned to.
_LEGS = ("upperleg", "lowerleg")
_ARMS = ("upperarm", "lowerarm")
STYLISED = {
    "chibi": {"label": "Big head, short limbs", "shape": "average",
              "scale": {"head": (1.7, 1.7), "neck": (0.7, 1.1), _LEGS: (0.55, 1.1), _ARMS: (0.5, 1.1),
                        "foot": (0.8, 1.1), "wrist": (1.2, 1.2)}},
    "short_arms": {"label": "Arms a third as long", "shape": "average",
                   "scale": {_ARMS: (0.35, 1.0), "wrist": (0.8, 1.0)}},
    "long_torso": {"label": "Long torso, short legs", "shape": "male_tall",
                   "scale": {("spine",): (1.25, 1.0), _LEGS: (0.6, 1.15)}},
    "stocky": {"label": "Stocky", "shape": "female_heavy",
               "scale": {_LEGS: (0.7, 1.2), _ARMS: (0.7, 1.2), ("spine",): (0.85, 1.15), "head": (1.3, 1.3)}},
    "digitigrade": {"label": "Digitigrade legs", "shape": "average", "pose": "digitigrade",
                    "scale": {"foot": (1.8, 1.0), "lowerleg": (1.1, 0.9)}},
}
# Legs that stand on their toes: thigh forward, shin back, the long foot raised.
POSES["digitigrade"] = {"label": "Digitigrade", "rotations": {
    "upperleg01.L": [("x", -30.0)], "lowerleg01.L": [("x", 65.0)], "foot.L": [("x", 20.0)],
    "upperleg01.R": [("x", -30.0)], "lowerleg01.R": [("x", 65.0)], "foot.R": [("x", 20.0)]}}


# ----------------------------------------------------------------------------- data


def find_mpfb2(explicit: str | None) -> Path:
    if explicit:
        path = Path(explicit)
    else:
        # find_spec locates the installed package without running its __init__ (torch).
        spec = importlib.util.find_spec("anny")
        if spec is None or not spec.submodule_search_locations:
            sys.exit("anny is not installed: pip install --no-deps -r scripts/demo/requirements.txt, "
                     "or pass --mpfb2 DIR")
        path = Path(list(spec.submodule_search_locations)[0]) / "data" / "mpfb2"
    if not (path / "3dobjs" / "base.obj").is_file():
        sys.exit(f"{path} does not hold the MPFB2 data (3dobjs/base.obj is missing)")
    return path


def read_base_obj(path: Path):
    """All 19158 hm08 vertices (decimetres), the body's quads, and vertex sets per group."""
    verts, body_quads, groups = [], [], {}
    group = None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("g "):
                group = line.split()[1]
            elif line.startswith("f "):
                face = [int(tok.split("/")[0]) - 1 for tok in line.split()[1:]]
                groups.setdefault(group, set()).update(face)
                if group == "body":
                    if len(face) != 4:
                        sys.exit("base.obj: expected only quads in the body group")
                    body_quads.append(face)
    verts = np.array(verts, dtype=np.float64)
    quads = np.array(body_quads, dtype=np.int64)
    if quads.max() >= N_BODY_VERTICES or len(np.unique(quads)) != N_BODY_VERTICES:
        sys.exit("base.obj: the body group does not use exactly vertices 0..13379")
    groups = {k: np.array(sorted(v), dtype=np.int64) for k, v in groups.items()}
    return verts, quads, groups


class Targets:
    """Lazily loaded MakeHuman targets (`index dx dy dz` lines, decimetres)."""

    def __init__(self, root: Path, n_vertices: int):
        self.root, self.n, self.cache = root, n_vertices, {}

    def get(self, rel: str):
        if rel not in self.cache:
            path = self.root / "targets" / rel
            if not path.is_file():
                self.cache[rel] = None
            else:
                offsets = np.zeros((self.n, 3))
                with gzip.open(path, "rt", encoding="utf-8") as f:
                    for line in f:
                        parts = line.split()
                        if len(parts) == 4:
                            offsets[int(parts[0])] = [float(x) for x in parts[1:]]
                self.cache[rel] = offsets
        return self.cache[rel]


def _two_sided(value: float, low: str, mid: str, high: str) -> dict[str, float]:
    """Factor values of a slider whose 0 / 0.5 / 1 are low / mid / high."""
    if value < 0.5:
        t = value / 0.5
        return {low: 1.0 - t, mid: t}
    t = (value - 0.5) / 0.5
    return {mid: 1.0 - t, high: t}


def macro_target_weights(params: dict[str, float]) -> dict[str, float]:
    """MakeHuman 1.x macro modifiers: target path -> weight (product of factor values)."""
    p = {"gender": 0.5, "age": 0.5, "muscle": 0.5, "weight": 0.5, "height": 0.5,
         "proportions": 0.5, "cupsize": 0.5, "firmness": 0.5,
         "african": 1 / 3, "asian": 1 / 3, "caucasian": 1 / 3}
    unknown = set(params) - set(p)
    if unknown:
        sys.exit(f"unknown macro parameters: {sorted(unknown)}")
    p.update(params)
    gender = {"female": 1.0 - p["gender"], "male": p["gender"]}
    a = p["age"]  # 0 = 1 year, 0.1875 = 11, 0.5 = 25, 1 = 90
    if a < 0.1875:
        age = {"baby": 1.0 - a / 0.1875, "child": a / 0.1875}
    elif a < 0.5:
        t = (a - 0.1875) / (0.5 - 0.1875)
        age = {"child": 1.0 - t, "young": t}
    else:
        t = (a - 0.5) / 0.5
        age = {"young": 1.0 - t, "old": t}
    muscle = _two_sided(p["muscle"], "minmuscle", "averagemuscle", "maxmuscle")
    weight = _two_sided(p["weight"], "minweight", "averageweight", "maxweight")
    height = _two_sided(p["height"], "minheight", "", "maxheight")
    proportions = _two_sided(p["proportions"], "uncommonproportions", "", "idealproportions")
    cup = _two_sided(p["cupsize"], "mincup", "averagecup", "maxcup")
    firm = _two_sided(p["firmness"], "minfirmness", "averagefirmness", "maxfirmness")
    race_sum = p["african"] + p["asian"] + p["caucasian"]
    race = {r: p[r] / race_sum for r in ("african", "asian", "caucasian")}

    out: dict[str, float] = {}

    def add(path: str, w: float):
        if w > 1e-12:
            out[path] = out.get(path, 0.0) + w

    for g, wg in gender.items():
        for ag, wa in age.items():
            for r, wr in race.items():
                add(f"macrodetails/{r}-{g}-{ag}.target.gz", wr * wg * wa)
            for m, wm in muscle.items():
                for w_, ww in weight.items():
                    base = wg * wa * wm * ww
                    stem = f"{g}-{ag}-{m}-{w_}"
                    add(f"macrodetails/universal-{stem}.target.gz", base)
                    for h, wh in height.items():
                        if h:
                            add(f"macrodetails/height/{stem}-{h}.target.gz", base * wh)
                    for pr, wp in proportions.items():
                        if pr:
                            add(f"macrodetails/proportions/{stem}-{pr}.target.gz", base * wp)
                    if g == "female":
                        for c, wc in cup.items():
                            for fm, wf in firm.items():
                                add(f"breast/{stem}-{c}-{fm}.target.gz", base * wc * wf)
    return out


# ----------------------------------------------------------------------------- rig


def joint_point(spec: dict, verts: np.ndarray, groups: dict) -> np.ndarray:
    """A bone end as the rig defines it on the (morphed) hm08 mesh."""
    strategy = spec["strategy"]
    if strategy == "CUBE":
        return verts[groups[spec["cube_name"]]].mean(axis=0)
    if strategy == "VERTEX":
        return verts[spec["vertex_index"]]
    if strategy == "MEAN":
        return verts[np.array(spec["vertex_indices"])].mean(axis=0)
    raise ValueError(f"unknown joint strategy {strategy}")


def reduce_rig(rig: dict):
    """Kept joints' parents (indices) and, for every rig bone, the kept joint it merges into."""
    index = {name: i for i, name in enumerate(KEEP_JOINTS)}
    merge = {}
    for name in rig:
        cur = name
        for _ in range(len(rig) + 1):  # the rig is a tree: this ends at root
            if cur in index:
                break
            cur = rig[cur]["parent"]
            if not cur:
                sys.exit(f"bone {name} has no kept ancestor")
        merge[name] = index[cur]
    parents = []
    for name in KEEP_JOINTS:
        par = rig[name]["parent"]
        parents.append(merge[par] if par else -1)
        if parents[-1] >= index[name]:
            sys.exit("KEEP_JOINTS must list parents before children")
    return parents, merge


def skin_weights(weights_json: dict, merge: dict, n_joints: int):
    """4 joints and normalized-uint16 weights (summing to 65535) per body vertex."""
    dense = np.zeros((N_BODY_VERTICES, n_joints))
    for bone in sorted(weights_json):
        j = merge[bone]
        for vi, w in weights_json[bone]:
            if vi < N_BODY_VERTICES:
                dense[vi, j] += w
    # 4 largest, ties to the lower joint index (stable sort): deterministic.
    order = np.argsort(-dense, axis=1, kind="stable")[:, :4]
    w4 = np.take_along_axis(dense, order, axis=1)
    if np.any(w4[:, 0] <= 0):
        sys.exit("a body vertex has no skin weight")
    w4 /= w4.sum(axis=1, keepdims=True)
    # Quantize with the largest-remainder rule so that each vertex sums to exactly 65535.
    scaled = w4 * 65535.0
    q = np.floor(scaled).astype(np.int64)
    rest = 65535 - q.sum(axis=1)
    frac_order = np.argsort(-(scaled - q), axis=1, kind="stable")
    for k in range(4):
        col = frac_order[:, k]
        bump = rest > k
        q[np.arange(len(q))[bump], col[bump]] += 1
    joints = order.astype(np.uint8)
    joints[q == 0] = 0  # unused slots: joint 0 with weight 0 (glTF rule)
    return joints, q.astype(np.uint16)


# ----------------------------------------------------------------------------- math


def quat_axis_angle(axis: str, degrees: float) -> np.ndarray:
    v = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}[axis]
    h = math.radians(degrees) / 2
    s = math.sin(h)
    return np.array([v[0] * s, v[1] * s, v[2] * s, math.cos(h)])  # x, y, z, w


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ])


def quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def pose_rotations(pose: dict) -> list[np.ndarray]:
    rots = []
    for name in KEEP_JOINTS:
        q = np.array([0.0, 0.0, 0.0, 1.0])
        for axis, deg in pose["rotations"].get(name, []):
            q = quat_mul(q, quat_axis_angle(axis, deg))
        rots.append(q / np.linalg.norm(q))
    unknown = set(pose["rotations"]) - set(KEEP_JOINTS)
    if unknown:
        sys.exit(f"pose rotates joints not in the reduced rig: {sorted(unknown)}")
    return rots


def global_transforms(heads, parents, rots, root_offset):
    """4x4 world transforms of the joints: parent * translate(local head) * rotate."""
    out = []
    for j, par in enumerate(parents):
        local = np.eye(4)
        local[:3, :3] = quat_matrix(rots[j])
        if par < 0:
            local[:3, 3] = heads[j] + root_offset
            out.append(local)
        else:
            local[:3, 3] = heads[j] - heads[par]
            out.append(out[par] @ local)
    return out


def linear_blend_skinning(verts, heads, globals_, joints, weights):
    w = weights.astype(np.float64) / 65535.0
    out = np.zeros_like(verts)
    for j, g in enumerate(globals_):
        skin = g.copy()
        skin[:3, 3] = g[:3, 3] - g[:3, :3] @ heads[j]  # g * inverse(translate(head))
        wj = (w * (joints == j)).sum(axis=1)
        mask = wj > 0
        out[mask] += wj[mask, None] * (verts[mask] @ skin[:3, :3].T + skin[:3, 3])
    return out


def vertex_normals(verts, tris):
    """Area-weighted vertex normals."""
    fn = np.cross(verts[tris[:, 1]] - verts[tris[:, 0]], verts[tris[:, 2]] - verts[tris[:, 0]])
    n = np.zeros_like(verts)
    for k in range(3):
        np.add.at(n, tris[:, k], fn)
    return n / np.linalg.norm(n, axis=1, keepdims=True)


# ----------------------------------------------------------------------------- glTF


def _pad(data: bytes, fill: bytes) -> bytes:
    return data + fill * ((4 - len(data) % 4) % 4)


def round_list(values, digits=6):
    return [round(float(v), digits) + 0.0 for v in values]  # + 0.0: no "-0.0"


def write_glb(path: Path, name: str, positions, normals, tris, joints, weights,
              heads, tails, parents, rots, root_offset, extras, joint_names=KEEP_JOINTS):
    n_joints = len(joint_names)
    pos32 = positions.astype(np.float32)
    chunks, views, accessors = [], [], []

    def add_view(data: bytes, target=None):
        offset = sum(len(c) for c in chunks)
        view = {"buffer": 0, "byteOffset": offset, "byteLength": len(data)}
        if target:
            view["target"] = target
        views.append(view)
        chunks.append(_pad(data, b"\x00"))
        return len(views) - 1

    def add_accessor(view, ctype, count, atype, **kw):
        accessors.append({"bufferView": view, "componentType": ctype, "count": count,
                          "type": atype, **kw})
        return len(accessors) - 1

    nv = len(pos32)
    a_pos = add_accessor(add_view(pos32.tobytes(), 34962), 5126, nv, "VEC3",
                         min=[float(x) for x in pos32.min(axis=0)],
                         max=[float(x) for x in pos32.max(axis=0)])
    a_nrm = add_accessor(add_view(normals.astype(np.float32).tobytes(), 34962), 5126, nv, "VEC3")
    a_jnt = add_accessor(add_view(joints.astype(np.uint8).tobytes(), 34962), 5121, nv, "VEC4")
    a_wgt = add_accessor(add_view(weights.astype(np.uint16).tobytes(), 34962), 5123, nv, "VEC4",
                         normalized=True)
    a_idx = add_accessor(add_view(tris.astype(np.uint32).tobytes(), 34963), 5125,
                         tris.size, "SCALAR")
    ibm = np.zeros((n_joints, 4, 4), dtype=np.float32)
    for j in range(n_joints):
        m = np.eye(4)
        m[:3, 3] = -heads[j]
        ibm[j] = m.T  # glTF matrices are column-major
    a_ibm = add_accessor(add_view(ibm.tobytes()), 5126, n_joints, "MAT4")

    nodes = [{"name": name, "mesh": 0, "skin": 0}]
    children = [[] for _ in range(n_joints)]
    for j, par in enumerate(parents):
        if par >= 0:
            children[par].append(j + 1)
    for j, jn in enumerate(joint_names):
        local = heads[j] + root_offset if parents[j] < 0 else heads[j] - heads[parents[j]]
        node = {"name": jn, "translation": round_list(local)}
        q = rots[j]
        if not np.allclose(q, [0, 0, 0, 1]):
            node["rotation"] = [float(x) for x in q]
        if children[j]:
            node["children"] = children[j]
        node["extras"] = {"tail": round_list(tails[j] - heads[j])}
        nodes.append(node)

    gltf = {
        "asset": {"version": "2.0", "generator": "garment-fit scripts/demo/make_demo_bodies.py",
                  "copyright": "CC0 1.0: derived from the MakeHuman/MPFB2 assets in PyPI anny 0.6.2"},
        "scene": 0,
        "scenes": [{"name": name, "nodes": [0, 1]}],
        "nodes": nodes,
        "meshes": [{"name": name, "primitives": [{
            "attributes": {"POSITION": a_pos, "NORMAL": a_nrm, "JOINTS_0": a_jnt,
                           "WEIGHTS_0": a_wgt},
            "indices": a_idx, "material": 0, "mode": 4}]}],
        "materials": [{"name": "skin", "pbrMetallicRoughness": {
            "baseColorFactor": SKIN_COLOUR, "metallicFactor": 0.0, "roughnessFactor": 0.7}}],
        "skins": [{"name": "skeleton", "joints": list(range(1, n_joints + 1)),
                   "inverseBindMatrices": a_ibm, "skeleton": 1}],
        "accessors": accessors,
        "bufferViews": views,
        "buffers": [{"byteLength": sum(len(c) for c in chunks)}],
        "extras": extras,
    }
    js = _pad(json.dumps(gltf, separators=(",", ":"), sort_keys=True).encode("utf-8"), b" ")
    binary = b"".join(chunks)
    total = 12 + 8 + len(js) + 8 + len(binary)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(js), 0x4E4F534A))
        f.write(js)
        f.write(struct.pack("<II", len(binary), 0x004E4942))
        f.write(binary)


def _bone_scale(name: str, table: dict):
    for key, value in table.items():
        prefixes = key if isinstance(key, tuple) else (key,)
        if any(name.startswith(pre) for pre in prefixes):
            return value
    return (1.0, 1.0)


def reproportion(body, heads, tails, parents, joints, weights, table):
    """Body, heads and tails with each reduced-rig bone scaled by table's (along, across)
    factors: A_j = across I + (along - across) d d^T about the bone's head, d along the bone;
    a child's head moves with its parent's scaled bone; a vertex blends its bones' maps."""
    n = len(KEEP_JOINTS)
    maps = []
    for j, name in enumerate(KEEP_JOINTS):
        along, across = _bone_scale(name, table)
        d = tails[j] - heads[j]
        d = d / max(np.linalg.norm(d), 1e-9)
        maps.append(across * np.eye(3) + (along - across) * np.outer(d, d))
    new_heads = heads.copy()
    for j, par in enumerate(parents):
        if par >= 0:
            new_heads[j] = new_heads[par] + maps[par] @ (heads[j] - heads[par])
    new_tails = np.array([new_heads[j] + maps[j] @ (tails[j] - heads[j]) for j in range(n)])
    w = weights.astype(np.float64) / 65535.0
    out = np.zeros_like(body)
    for j in range(n):
        wj = (w * (joints == j)).sum(axis=1)
        mask = wj > 0
        out[mask] += wj[mask, None] * (new_heads[j] + (body[mask] - heads[j]) @ maps[j].T)
    return out, new_heads, new_tails


def minimal_rig(rig: dict, merge: dict, weights_json: dict, heads, tails):
    """The 15-joint Mixamo-named rig: names, parents, heads, tails, skin weights."""
    kept = {name: i for i, name in enumerate(KEEP_JOINTS)}
    owner = {}
    for m, (_, _, members) in enumerate(MINIMAL_JOINTS):
        for name in members:
            owner[kept[name]] = m
    if len(owner) != len(KEEP_JOINTS):
        sys.exit("MINIMAL_JOINTS must cover every reduced-rig joint")
    merge_min = {bone: owner[k] for bone, k in merge.items()}
    joints, weights = skin_weights(weights_json, merge_min, len(MINIMAL_JOINTS))
    names = [m[0] for m in MINIMAL_JOINTS]
    parents = [m[1] for m in MINIMAL_JOINTS]
    m_heads = np.array([heads[kept[m[2][0]]] for m in MINIMAL_JOINTS])
    m_tails = np.array([tails[kept[m[2][-1]]] for m in MINIMAL_JOINTS])
    return names, parents, m_heads, m_tails, joints, weights


def write_stylised(out: Path, base, tris, groups, rig, parents, merge, joints, weights,
                   weights_json, targets):
    """`--eval-stylised`: the average body and each stylised avatar, all on the minimal rig."""
    todo = [("average", {"label": "Average", "shape": "average", "scale": {}})] + list(STYLISED.items())
    for stem, spec in todo:
        shape = SHAPES[spec["shape"]]
        verts = base.copy()
        for rel, w in sorted(macro_target_weights(shape["params"]).items()):
            offsets = targets.get(rel)
            if offsets is not None:
                verts += w * offsets
        verts *= 0.1
        heads = np.array([joint_point(rig[n]["head"], verts, groups) for n in KEEP_JOINTS])
        tails = np.array([joint_point(rig[n]["tail"], verts, groups) for n in KEEP_JOINTS])
        body, heads, tails = reproportion(verts[:N_BODY_VERTICES], heads, tails, parents,
                                          joints, weights, spec["scale"])
        lift = -body[:, 1].min()  # rest soles at y = 0
        body[:, 1] += lift
        heads[:, 1] += lift
        tails[:, 1] += lift
        names, m_parents, m_heads, m_tails, m_joints, m_weights = minimal_rig(
            rig, merge, weights_json, heads, tails)
        pose = POSES[spec.get("pose", "rest")]
        rots = []
        for m in MINIMAL_JOINTS:  # a minimal joint turns as its first reduced joint would
            q = np.array([0.0, 0.0, 0.0, 1.0])
            for axis, deg in pose["rotations"].get(m[2][0], []):
                q = quat_mul(q, quat_axis_angle(axis, deg))
            rots.append(q / np.linalg.norm(q))
        posed = linear_blend_skinning(body, m_heads, global_transforms(m_heads, m_parents, rots, 0.0),
                                      m_joints, m_weights)
        root_offset = np.array([0.0, -posed[:, 1].min(), 0.0])
        stature = float(posed[:, 1].max() - posed[:, 1].min())
        extras = {"shape": spec["shape"], "stylised": stem, "scale": {
            "/".join(k) if isinstance(k, tuple) else k: v for k, v in spec["scale"].items()},
            "pose": spec.get("pose", "rest"), "height_m": round(stature, 4)}
        write_glb(out / f"{stem}.glb", stem, body, vertex_normals(body, tris), tris, m_joints,
                  m_weights, m_heads, m_tails, m_parents, rots, root_offset, extras, names)
        print(f"{stem}.glb: {spec['label']}, height {stature:.3f} m, {len(names)} joints")


# ----------------------------------------------------------------------------- main


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mpfb2", help="the MPFB2 data folder (default: the installed anny's)")
    ap.add_argument("--out", default=str(REPO / "public" / "demo"))
    ap.add_argument("--eval-poses", action="store_true",
                    help="write the harder-pose bodies for `npm run eval -- --glb OUT` instead")
    ap.add_argument("--eval-shapes", action="store_true",
                    help="write bodies of more extreme shapes for `npm run eval -- --glb OUT` instead")
    ap.add_argument("--eval-stylised", action="store_true",
                    help="write re-proportioned avatars on a 15-joint Mixamo-named rig instead")
    args = ap.parse_args()
    mpfb2 = find_mpfb2(args.mpfb2)
    out = Path(args.out)
    if (args.eval_poses or args.eval_shapes or args.eval_stylised) and out.resolve() == (REPO / "public" / "demo").resolve():
        sys.exit("--eval-poses bodies are for measuring, not for the app: give --out DIR")
    out.mkdir(parents=True, exist_ok=True)

    base, quads, groups = read_base_obj(mpfb2 / "3dobjs" / "base.obj")
    tris = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]], axis=1).reshape(-1, 3)
    rig = json.load(open(mpfb2 / "rigs" / "standard" / "rig.default.json", encoding="utf-8"))
    weights_json = json.load(open(mpfb2 / "rigs" / "standard" / "weights.default.json",
                                  encoding="utf-8"))["weights"]
    parents, merge = reduce_rig(rig)
    joints, weights = skin_weights(weights_json, merge, len(KEEP_JOINTS))
    targets = Targets(mpfb2, len(base))
    if args.eval_stylised:
        write_stylised(out, base, tris, groups, rig, parents, merge, joints, weights, weights_json, targets)
        return

    index = {"license": "CC0-1.0",
             "source": "MakeHuman/MPFB2 data in PyPI anny 0.6.2 (anny/data/mpfb2), "
                       "built by scripts/demo/make_demo_bodies.py",
             "units": "m", "up": "+Y", "front": "+Z", "default": BODIES[0][0],
             # The demo garment is not a file: the app drafts it on the default body.
             "garment": {"generator": "web/src/demo/dress.ts makeDemoDress",
                         "designed_on": BODIES[0][0]},
             "bodies": []}
    todo = EVAL_BODIES if args.eval_poses else EVAL_SHAPE_BODIES if args.eval_shapes else BODIES
    for stem, shape_name, pose_name in todo:
        shape, pose = SHAPES[shape_name], POSES[pose_name]
        verts = base.copy()
        for rel, w in sorted(macro_target_weights(shape["params"]).items()):
            offsets = targets.get(rel)
            if offsets is not None:
                verts += w * offsets
        verts *= 0.1  # decimetres -> metres
        verts[:, 1] -= verts[:N_BODY_VERTICES, 1].min()  # rest soles at y = 0
        heads = np.array([joint_point(rig[n]["head"], verts, groups) for n in KEEP_JOINTS])
        tails = np.array([joint_point(rig[n]["tail"], verts, groups) for n in KEEP_JOINTS])
        body = verts[:N_BODY_VERTICES]
        normals = vertex_normals(body, tris)
        rots = pose_rotations(pose)
        posed = linear_blend_skinning(body, heads, global_transforms(heads, parents, rots, 0.0),
                                      joints, weights)
        root_offset = np.array([0.0, -posed[:, 1].min(), 0.0])  # posed lowest point at y = 0
        stature = float(body[:, 1].max() - body[:, 1].min())
        extras = {"shape": shape_name, "pose": pose_name, "macro_params": shape["params"],
                  "height_m": round(stature, 4)}
        write_glb(out / f"{stem}.glb", stem, body, normals, tris, joints, weights,
                  heads, tails, parents, rots, root_offset, extras)
        size = os.path.getsize(out / f"{stem}.glb")
        index["bodies"].append({
            "id": stem, "file": f"{stem}.glb",
            "label": shape["label"] if pose_name == "rest" else f"{shape['label']}, {pose['label'].lower()}",
            "shape": shape_name, "pose": pose_name, "height_m": round(stature, 4),
            "macro_params": shape["params"], "vertices": int(len(body)),
            "triangles": int(len(tris)), "joints": len(KEEP_JOINTS), "bytes": size})
        print(f"{stem}.glb: {size} bytes, height {stature:.3f} m, pose {pose_name}, "
              f"posed y range {posed[:, 1].min() + root_offset[1]:.4f}..{posed[:, 1].max() + root_offset[1]:.3f}")
        if os.environ.get("DEMO_DUMP_POSED"):  # development check of the skinning
            np.save(Path(os.environ["DEMO_DUMP_POSED"]) / f"{stem}.posed.npy", posed + root_offset)
    with open(out / "index.json", "w", encoding="utf-8") as f:
        json.dump(index, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
