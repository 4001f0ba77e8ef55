"""A body whose mesh is not MakeHuman's, for `npm run eval -- --body-obj OUT.obj`: the body's own
inside (signed distance) sampled on a grid and contoured by marching cubes, so that vertices,
faces, density and topology all differ while the shape and the skeleton stay.

    python tests/eval/remesh_body.py BODY.obj OUT.obj [GRID_MM]

Needs numpy, libigl and scikit-image (pip install numpy libigl scikit-image).
"""
import sys

import igl
import numpy as np
from skimage import measure


def load_obj(path):
    verts, faces = [], []
    for line in open(path):
        p = line.split()
        if p and p[0] == 'v':
            verts.append([float(x) for x in p[1:4]])
        elif p and p[0] == 'f':
            idx = [int(x.split('/')[0]) - 1 for x in p[1:]]
            faces += [[idx[0], idx[k], idx[k + 1]] for k in range(1, len(idx) - 1)]
    return np.array(verts), np.array(faces, dtype=np.int64)


def main():
    body, out = sys.argv[1], sys.argv[2]
    h = float(sys.argv[3]) / 1000 if len(sys.argv) > 3 else 0.008
    v, f = load_obj(body)
    lo, hi = v.min(0) - 3 * h, v.max(0) + 3 * h
    dims = np.ceil((hi - lo) / h).astype(int) + 1
    axes = [lo[k] + h * np.arange(dims[k]) for k in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing='ij'), -1).reshape(-1, 3)
    s = np.asarray(igl.signed_distance(grid, v, f)[0]).reshape(dims)
    verts, faces, _, _ = measure.marching_cubes(s, 0.0, spacing=(h, h, h))
    verts += lo
    # Outward faces: the divergence theorem gives a positive volume for them.
    n = np.cross(verts[faces[:, 1]] - verts[faces[:, 0]], verts[faces[:, 2]] - verts[faces[:, 0]])
    if np.einsum('ij,ij->', verts[faces].mean(1), n) < 0:
        faces = faces[:, [0, 2, 1]]
    with open(out, 'w') as o:
        o.write(f'# {body} remeshed by marching cubes on a {h * 1000:g} mm grid\n')
        for p in verts:
            o.write(f'v {p[0]:.6f} {p[1]:.6f} {p[2]:.6f}\n')
        for t in faces:
            o.write(f'f {t[0] + 1} {t[1] + 1} {t[2] + 1}\n')
    print(f'{out}: {len(verts)} vertices, {len(faces)} faces')


if __name__ == '__main__':
    main()
