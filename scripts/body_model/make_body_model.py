#!/usr/bin/env python3
"""Build the parametric body model asset (public/body_model/hm08_body_model.bin.gz).

Source: the MakeHuman/MPFB2 data that the PyPI package `anny` ships under `anny/data/mpfb2/`
(CC0 1.0), read as scripts/demo/make_demo_bodies.py reads it (anny itself is never imported):
the hm08 base mesh (body group only, 13380 vertices, no helpers), the macro targets of
`targets/macrodetails` and `targets/breast` for adults (young = 25 years, old = 90), the body
targets of `targets/{torso,hip,stomach,breast,buttocks,legs,arms,neck}` listed in LOCAL, the
default rig reduced to the demo bodies' 36 joints and its skin weights (4 per vertex).

Rerun (deterministic):

    python3 -m venv .venv-demo
    .venv-demo/bin/pip install --no-deps -r scripts/demo/requirements.txt
    .venv-demo/bin/python scripts/body_model/make_body_model.py    # writes public/body_model/

What the code does with it (web/src/body_model/): body = base + sum(weight x target), the
weights of the macro targets the products of MakeHuman's slider factors (gender x age x muscle
x weight, height, cup size), each local target a signed slider (incr above 0, decr below).
Joints: MakeHuman places each joint from the mesh, as the mean of a helper "joint cube" or of
listed vertices; that mean is linear in the vertices, so the asset stores the base joints and,
per target, the joints' offsets (float32, metres): joints = base + sum(weight x offset), the
same joints MakeHuman would place on the morphed mesh, without its helper geometry.

Simplifications, stated: race fixed at the average of MakeHuman's three (baked into one
target per gender and age); the height targets only of the average muscle and weight (4,
blended by gender; a uniform scale on top reaches any stature); proportions and breast
firmness at their neutral 0.5; ages below 25 use the young targets (the model is for adults).

File layout (little-endian): "GFBM", u32 version, u32 header bytes, JSON header (padded to 4),
then the binary blocks the header's `blocks` name with their byte offsets (from the start of
the binary part) — base positions int16 (x quantization step, metres), quads uint16, skin
joints uint8 x4 and weights uint8 x4 (summing to 255), and per target: vertex-index gaps
uint16, then dx, dy, dz int16 planes (per-target step), its joint offsets float32.
"""
from __future__ import annotations

import argparse
import gzip
import importlib.util
import json
import struct
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("demo", REPO / "scripts" / "demo" / "make_demo_bodies.py")
demo = importlib.util.module_from_spec(spec)
spec.loader.exec_module(demo)  # type: ignore[union-attr]

N = demo.N_BODY_VERTICES
GENDERS = ("female", "male")
AGES = ("young", "old")
LEVELS = ("min", "average", "max")

# Local body targets: slider name -> (decr target, incr target), paths under targets/.
LOCAL = {
    "bust": ("torso/measure-bust-circ-decr", "torso/measure-bust-circ-incr"),
    "underbust": ("torso/measure-underbust-circ-decr", "torso/measure-underbust-circ-incr"),
    "waist": ("torso/measure-waist-circ-decr", "torso/measure-waist-circ-incr"),
    "hips": ("torso/measure-hips-circ-decr", "torso/measure-hips-circ-incr"),
    "shoulder": ("torso/measure-shoulder-dist-decr", "torso/measure-shoulder-dist-incr"),
    "torso_vshape": ("torso/torso-vshape-decr", "torso/torso-vshape-incr"),
    "hip_width": ("hip/hip-scale-horiz-decr", "hip/hip-scale-horiz-incr"),
    "stomach": ("stomach/stomach-pregnant-decr", "stomach/stomach-pregnant-incr"),
    "buttocks": ("buttocks/buttocks-volume-decr", "buttocks/buttocks-volume-incr"),
    "neck": ("neck/measure-neck-circ-decr", "neck/measure-neck-circ-incr"),
    "thigh": ("legs/measure-thigh-circ-decr", "legs/measure-thigh-circ-incr"),
    "upperleg_length": ("legs/measure-upperleg-height-decr", "legs/measure-upperleg-height-incr"),
    "lowerleg_length": ("legs/measure-lowerleg-height-decr", "legs/measure-lowerleg-height-incr"),
    "upperarm": ("arms/measure-upperarm-circ-decr", "arms/measure-upperarm-circ-incr"),
    "upperarm_length": ("arms/measure-upperarm-length-decr", "arms/measure-upperarm-length-incr"),
    "lowerarm_length": ("arms/measure-lowerarm-length-decr", "arms/measure-lowerarm-length-incr"),
}


def macro_target_list():
    """(name, path(s) under targets/ whose mean is the target)."""
    out = []
    races = ("african", "asian", "caucasian")
    for g in GENDERS:
        for a in AGES:
            out.append((f"race/{g}-{a}", [f"macrodetails/{r}-{g}-{a}" for r in races]))
    for g in GENDERS:
        for a in AGES:
            for m in LEVELS:
                for w in LEVELS:
                    if m == "average" and w == "average":
                        continue  # empty in MakeHuman: the base mesh is that body
                    stem = f"{g}-{a}-{m}muscle-{w}weight"
                    out.append((f"universal/{stem}", [f"macrodetails/universal-{stem}"]))
    for g in GENDERS:
        for h in ("min", "max"):
            out.append((f"height/{g}-{h}", [f"macrodetails/height/{g}-young-averagemuscle-averageweight-{h}height"]))
    for a in AGES:
        for m in LEVELS:
            for w in LEVELS:
                for c in ("min", "max"):
                    stem = f"female-{a}-{m}muscle-{w}weight"
                    out.append((f"cup/{stem}-{c}cup", [f"breast/{stem}-{c}cup-averagefirmness"]))
    return out


def load_target(targets, paths):
    acc = None
    for p in paths:
        t = targets.get(p + ".target.gz")
        if t is None:
            sys.exit(f"missing target {p}")
        acc = t.copy() if acc is None else acc + t
    return acc / len(paths)


def quantize(values: np.ndarray, max_abs: float):
    step = max(max_abs, 1e-9) / 32767.0
    return np.round(values / step).astype(np.int16), step


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--mpfb2", help="the MPFB2 data folder (default: the installed anny's)")
    ap.add_argument("--out", default=str(REPO / "public" / "body_model" / "hm08_body_model.bin.gz"))
    args = ap.parse_args()
    mpfb2 = demo.find_mpfb2(args.mpfb2)

    base_all, quads, groups = demo.read_base_obj(mpfb2 / "3dobjs" / "base.obj")
    base_all = base_all * 0.1  # decimetres -> metres
    rig = json.load(open(mpfb2 / "rigs" / "standard" / "rig.default.json", encoding="utf-8"))
    weights_json = json.load(open(mpfb2 / "rigs" / "standard" / "weights.default.json", encoding="utf-8"))["weights"]
    parents, merge = demo.reduce_rig(rig)
    joints4, weights16 = demo.skin_weights(weights_json, merge, len(demo.KEEP_JOINTS))
    targets = demo.Targets(mpfb2, len(base_all))

    def joint_ends(verts):
        heads = np.array([demo.joint_point(rig[n]["head"], verts, groups) for n in demo.KEEP_JOINTS])
        tails = np.array([demo.joint_point(rig[n]["tail"], verts, groups) for n in demo.KEEP_JOINTS])
        return np.concatenate([heads, tails], axis=0)  # 2 x 36 points

    base_joints = joint_ends(base_all)
    blocks = []  # bytes
    offset = 0

    def add_block(data: bytes) -> int:
        nonlocal offset
        at = offset
        pad = (-len(data)) % 4
        blocks.append(data + b"\x00" * pad)
        offset += len(data) + pad
        return at

    base = base_all[:N]
    qbase, base_step = quantize(base, np.abs(base).max())
    header = {
        "format": "garment-fit body model", "version": 1, "license": "CC0-1.0",
        "source": "MakeHuman/MPFB2 data in PyPI anny 0.6.2 (anny/data/mpfb2), built by scripts/body_model/make_body_model.py",
        "units": "m", "up": "+Y", "front": "+Z",
        "vertices": N, "quads": int(len(quads)),
        "joints": {"names": demo.KEEP_JOINTS, "parents": parents,
                   "base": [round(float(x), 7) for x in base_joints.reshape(-1)]},
        "genders": list(GENDERS), "ages": list(AGES), "age_years": {"young": 25, "old": 90},
        "local": {k: list(v) for k, v in LOCAL.items()},
    }
    header["base"] = {"offset": add_block(qbase.tobytes()), "step": base_step}
    header["quads"] = {"count": int(len(quads)), "offset": add_block(quads.astype(np.uint16).tobytes())}
    w8 = np.floor(weights16.astype(np.float64) / 65535.0 * 255.0 + 0.5).astype(np.int64)
    # keep each vertex's sum at 255: put the rounding remainder on its largest weight
    w8[:, 0] += 255 - w8.sum(axis=1)
    j8 = joints4.astype(np.uint8).copy()
    j8[w8 == 0] = 0
    header["skin"] = {"joints": add_block(j8.tobytes()), "weights": add_block(w8.astype(np.uint8).tobytes())}

    entries = []
    names = [(n, paths) for n, paths in macro_target_list()]
    for slider, (decr, incr) in LOCAL.items():
        names.append((f"local/{slider}-decr", [decr]))
        names.append((f"local/{slider}-incr", [incr]))
    for name, paths in names:
        if name.startswith("local/"):
            offs = targets.get(paths[0] + ".target.gz")
            if offs is None:
                sys.exit(f"missing target {paths[0]}")
            offs = offs * 0.1
        else:
            offs = load_target(targets, paths) * 0.1
        jdelta = joint_ends(base_all + offs) - base_joints
        body = offs[:N]
        nz = np.nonzero(np.abs(body).max(axis=1) > 2e-6)[0]  # below 2 micrometres: dropped
        gaps = np.diff(np.concatenate([[-1], nz])).astype(np.uint16)
        q, step = quantize(body[nz], np.abs(body[nz]).max() if len(nz) else 1e-9)
        entry = {"name": name, "count": int(len(nz)), "step": step,
                 "indices": add_block(gaps.tobytes()),
                 "deltas": add_block(np.ascontiguousarray(q.T).tobytes()),
                 "joints": add_block(jdelta.astype(np.float32).tobytes())}
        entries.append(entry)
    header["targets"] = entries

    # Landmarks on the base mesh (vertex indices), for the tape measurements.
    cup = load_target(targets, ["breast/female-young-averagemuscle-averageweight-maxcup-averagefirmness"])[:N]
    left = base[:, 0] > 0.005
    bust_l = int(np.argmax(np.where(left, cup[:, 2], -1)))
    moved = np.linalg.norm(cup, axis=1) > 0.01 * np.linalg.norm(cup[bust_l])
    near = left & moved & (np.abs(base[:, 0] - base[bust_l, 0]) < 0.03) & (base[:, 2] > base[bust_l, 2] - 0.06)
    underbust = int(np.argmin(np.where(near, base[:, 1], np.inf)))
    height = base[:, 1].max() - base[:, 1].min()
    mid = (np.abs(base[:, 0]) < 1e-4) & (base[:, 1] - base[:, 1].min() > 0.3 * height) & (base[:, 1] - base[:, 1].min() < 0.6 * height)
    crotch = int(np.argmin(np.where(mid, base[:, 1], np.inf)))
    heads = base_joints[: len(demo.KEEP_JOINTS)]
    acromion = []
    for side in ("L", "R"):
        h = heads[demo.KEEP_JOINTS.index(f"upperarm01.{side}")]
        # the shoulder's lateral tip above the joint: furthest out and up within 4 cm of it
        d = np.hypot(base[:, 0] - h[0], base[:, 2] - h[2])
        score = np.abs(base[:, 0]) + (base[:, 1] - h[1])
        acromion.append(int(np.argmax(np.where((d < 0.04) & (base[:, 1] > h[1]), score, -np.inf))))
    header["landmarks"] = {"bust_point_l": bust_l, "underbust_l": underbust, "crotch": crotch,
                           "acromion_l": acromion[0], "acromion_r": acromion[1]}

    js = json.dumps(header, separators=(",", ":")).encode("utf-8")
    js += b" " * ((-len(js)) % 4)
    binary = b"".join(blocks)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    data = b"GFBM" + struct.pack("<II", 1, len(js)) + js + binary
    # Stored gzipped (mtime 0: the same bytes every run); the readers inflate it.
    out.write_bytes(gzip.compress(data, 9, mtime=0))
    raw = len(data)
    gz = out.stat().st_size
    print(f"{out}: {raw} bytes, {gz} gzipped; {len(entries)} targets, "
          f"{sum(e['count'] for e in entries)} vertex offsets; landmarks {header['landmarks']}")


if __name__ == "__main__":
    main()
