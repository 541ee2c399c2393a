#!/usr/bin/env python3
"""Where are the worst hexes of a hexgen mesh? (a measurement tool, not part of ctest)

usage: worst_hexes.py MESH.vtu [MESH.vtu ...] [--worst N] [--below T]
For each mesh: the scaled Jacobian (Verdict, 9 samples) of every hex, recomputed here, and for the N worst
hexes (default 8): value, kind (buffer = region 1, transition = 2-refinement template hex, core), tree level,
number of faces on the boundary, number of boundary vertices, which sample is the minimum (corner 0-7 or
centre 8) and the hex centre. Then a table of how many hexes below T (default 0.3 and 0.5) fall in each kind
and boundary-face count, and the mean scaled Jacobian per kind. Needs meshio and numpy (/usr/bin/python3)."""
import sys
from collections import Counter

import meshio
import numpy as np

# VTK hex corner order: 0-3 bottom, 4-7 top; neighbours of each corner in right-handed order.
NB = [(1, 3, 4), (2, 0, 5), (3, 1, 6), (0, 2, 7), (7, 5, 0), (4, 6, 1), (5, 7, 2), (6, 4, 3)]
FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]


def samples(P):
    """P: (n, 8, 3) -> (n, 9) normalised Jacobian samples."""
    out = []
    for c, (a, b, d) in enumerate(NB):
        e1, e2, e3 = P[:, a] - P[:, c], P[:, b] - P[:, c], P[:, d] - P[:, c]
        out.append((e1, e2, e3))
    x1 = (P[:, 1] - P[:, 0]) + (P[:, 2] - P[:, 3]) + (P[:, 5] - P[:, 4]) + (P[:, 6] - P[:, 7])
    x2 = (P[:, 3] - P[:, 0]) + (P[:, 2] - P[:, 1]) + (P[:, 7] - P[:, 4]) + (P[:, 6] - P[:, 5])
    x3 = (P[:, 4] - P[:, 0]) + (P[:, 5] - P[:, 1]) + (P[:, 6] - P[:, 2]) + (P[:, 7] - P[:, 3])
    out.append((x1, x2, x3))
    q = []
    for e1, e2, e3 in out:
        det = np.einsum("ij,ij->i", e1, np.cross(e2, e3))
        n = np.sqrt((e1 * e1).sum(1) * (e2 * e2).sum(1) * (e3 * e3).sum(1))
        q.append(np.where(n > 0, det / np.where(n > 0, n, 1), -1.0))
    return np.stack(q, axis=1)


def analyse(path, worst, belows):
    m = meshio.read(path)
    H = np.concatenate([c.data for c in m.cells if c.type == "hexahedron"])
    X = m.points
    cd = {k: np.concatenate([np.asarray(a).ravel() for a in v]) for k, v in m.cell_data.items()}
    S = samples(X[H])
    sj = S.min(1)
    arg = S.argmin(1)
    # boundary faces: faces used by one hex
    keys = {}
    for h, hx in enumerate(H):
        for f in FACES:
            k = tuple(sorted(hx[list(f)]))
            keys[k] = keys.get(k, 0) + 1
    bface = np.zeros(len(H), int)
    bvert = np.zeros(len(X), bool)
    for h, hx in enumerate(H):
        for f in FACES:
            k = tuple(sorted(hx[list(f)]))
            if keys[k] == 1:
                bface[h] += 1
                bvert[list(k)] = True
    nbv = bvert[H].sum(1)
    region = cd.get("region", np.zeros(len(H), int))
    trans = cd.get("transition", np.zeros(len(H), int))
    level = cd.get("level", np.zeros(len(H), int))
    kind = np.where(region == 1, "buffer", np.where(trans != 0, "transition", "core"))
    kind = np.where((region == 1) & (trans != 0), "buffer/trans", kind)
    diag = np.linalg.norm(X.max(0) - X.min(0))
    print(f"## {path}: {len(H)} hexes, min SJ {sj.min():.3f}, mean {sj.mean():.3f}")
    print("| SJ | kind | level | boundary faces | boundary verts | min at | centre (/diag) |")
    print("|---:|---|---:|---:|---:|---|---|")
    lo = X.min(0)
    for h in np.argsort(sj)[:worst]:
        c = (X[H[h]].mean(0) - lo) / diag
        at = "centre" if arg[h] == 8 else f"corner {arg[h]}" + (" (bdry)" if bvert[H[h][arg[h]]] else "")
        print(f"| {sj[h]:.3f} | {kind[h]} | {level[h]} | {bface[h]} | {nbv[h]} | {at} | {c[0]:.3f} {c[1]:.3f} {c[2]:.3f} |")
    for t in belows:
        sel = sj < t
        print(f"below {t}: {sel.sum()} hexes; by kind {dict(Counter(kind[sel]))}; by boundary faces {dict(Counter(bface[sel]))}")
    print("mean SJ by kind: " + ", ".join(f"{k} {sj[kind == k].mean():.3f} ({(kind == k).sum()})" for k in sorted(set(kind))))
    print()


if __name__ == "__main__":
    args = sys.argv[1:]
    worst, belows, files = 8, [0.3, 0.5], []
    i = 0
    while i < len(args):
        if args[i] == "--worst":
            worst = int(args[i + 1]); i += 2
        elif args[i] == "--below":
            belows = [float(x) for x in args[i + 1].split(",")]; i += 2
        else:
            files.append(args[i]); i += 1
    if not files:
        print(__doc__)
        sys.exit(2)
    for f in files:
        analyse(f, worst, belows)
