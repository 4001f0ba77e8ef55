"""Look at a fit: body and fitted garment drawn with a z-buffer from the front, side and back,
faces that flipped against the garment as given in red. numpy + Pillow only.

    python tests/eval/render.py BODY.obj GARMENT_IN.obj FITTED.obj OUT.png

(`npm run eval -- --out DIR` writes the fitted OBJs.)
"""
import sys

import numpy as np
from PIL import Image


def load_obj(path):
    verts, faces = [], []
    for line in open(path):
        p = line.split()
        if not p:
            continue
        if p[0] == 'v':
            verts.append([float(x) for x in p[1:4]])
        elif p[0] == 'f':
            idx = [int(x.split('/')[0]) for x in p[1:]]
            idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(verts), np.array(faces, dtype=np.int64)


def normals(v, f):
    return np.cross(v[f[:, 1]] - v[f[:, 0]], v[f[:, 2]] - v[f[:, 0]])


def draw(meshes, yaw, width=420, height=560):
    """Orthographic view turned by yaw about +Y; meshes: (V, F, per-face RGB)."""
    rot = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
    pts = np.vstack([v for v, _, _ in meshes]) @ rot.T
    lo, hi = pts.min(0), pts.max(0)
    scale = 0.92 * min(width / (hi[0] - lo[0]), height / (hi[1] - lo[1]))
    centre = (lo + hi) / 2
    image = np.full((height, width, 3), 0.96)
    depth = np.full((height, width), -np.inf)
    light = np.array([0.3, 0.4, 1.0]) / np.linalg.norm([0.3, 0.4, 1.0])
    for v, f, colours in meshes:
        p = v @ rot.T
        x = (p[:, 0] - centre[0]) * scale + width / 2
        y = height / 2 - (p[:, 1] - centre[1]) * scale
        n = normals(p, f)
        shade = 0.3 + 0.7 * np.abs(n @ light) / (np.linalg.norm(n, axis=1) + 1e-30)
        for t, tri in enumerate(f):
            tx, ty, tz = x[tri], y[tri], p[tri, 2]
            x0, x1 = max(0, int(tx.min())), min(width - 1, int(np.ceil(tx.max())))
            y0, y1 = max(0, int(ty.min())), min(height - 1, int(np.ceil(ty.max())))
            det = (ty[1] - ty[2]) * (tx[0] - tx[2]) + (tx[2] - tx[1]) * (ty[0] - ty[2])
            if x1 < x0 or y1 < y0 or abs(det) < 1e-12:
                continue
            gx, gy = np.meshgrid(np.arange(x0, x1 + 1) + 0.5, np.arange(y0, y1 + 1) + 0.5)
            a = ((ty[1] - ty[2]) * (gx - tx[2]) + (tx[2] - tx[1]) * (gy - ty[2])) / det
            b = ((ty[2] - ty[0]) * (gx - tx[2]) + (tx[0] - tx[2]) * (gy - ty[2])) / det
            c = 1 - a - b
            z = a * tz[0] + b * tz[1] + c * tz[2]
            win = depth[y0:y1 + 1, x0:x1 + 1]
            hit = (a >= 0) & (b >= 0) & (c >= 0) & (z > win)
            win[hit] = z[hit]
            image[y0:y1 + 1, x0:x1 + 1][hit] = shade[t] * colours[t]
    return image


def main():
    body, garment_in, fitted, out = sys.argv[1:5]
    bv, bf = load_obj(body)
    g0, gf = load_obj(garment_in)
    g, _ = load_obj(fitted)
    flipped = np.einsum('ij,ij->i', normals(g0, gf), normals(g, gf)) <= 0
    garment_colours = np.where(flipped[:, None], [[0.9, 0.1, 0.1]], [[0.3, 0.45, 0.9]])
    body_colours = np.tile([0.92, 0.72, 0.6], (len(bf), 1))
    meshes = [(bv, bf, body_colours), (g, gf, garment_colours)]
    views = [draw(meshes, yaw) for yaw in (0.0, np.pi / 2.2, np.pi)]
    Image.fromarray((np.hstack(views) * 255).astype(np.uint8)).save(out)
    print(f'{out}: {int(flipped.sum())} flipped faces in red')


if __name__ == '__main__':
    main()
