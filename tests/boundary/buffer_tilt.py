#!/usr/bin/env python3
"""How far are the buffer hexes sheared? (a measurement tool, not part of ctest)

usage: buffer_tilt.py MESH.vtu [MESH.vtu ...]      (a final mesh: "region" and "transition" cell data)
A buffer hex (region 1) joins a core boundary quad to its quad on the surface. Its four edges between the two
quads ("legs") should stand along the surface quad's normal; when the surface vertices end up beside their core
vertices (the projection or the smoothing slid them along the surface) the legs tilt and the hex shears. Prints,
for buffer hexes on plain core faces and on 2-refinement template faces (where a level change meets the
surface), the count, percentiles of the largest leg tilt (degrees from the surface quad's normal) and of the
scaled Jacobian (Verdict, 9 samples, as worst_hexes.py). Needs meshio and numpy (/usr/bin/python3)."""
import os
import sys

import meshio
import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "quality"))
from worst_hexes import FACES, NB, samples  # noqa: E402

OPPOSITE = {0: 1, 1: 0, 2: 4, 3: 5, 4: 2, 5: 3}  # FACES index of the opposite face


def analyse(path):
    m = meshio.read(path)
    H = np.concatenate([c.data for c in m.cells if c.type == "hexahedron"])
    X = m.points
    cd = {k: np.concatenate([np.asarray(a).ravel() for a in v]) for k, v in m.cell_data.items()}
    if "region" not in cd or "transition" not in cd:
        print(f"## {path}: no 'region' / 'transition' cell data (a final hexgen mesh has both)")
        return
    region, trans = cd["region"], cd["transition"] != 0
    sj = samples(X[H]).min(axis=1)
    count = {}
    for hx in H:
        for f in FACES:
            k = tuple(sorted(hx[list(f)]))
            count[k] = count.get(k, 0) + 1
    rows = {False: [], True: []}
    for h in np.where(region == 1)[0]:
        hx = list(H[h])
        for fi, f in enumerate(FACES):
            q = H[h][list(f)]
            if count[tuple(sorted(q))] != 1:
                continue
            P = X[q]
            n = np.cross(P[2] - P[0], P[3] - P[1])
            n /= max(np.linalg.norm(n), 1e-300)
            inner = set(H[h][list(FACES[OPPOSITE[fi]])])
            tilt = 0.0
            for c in (hx.index(v) for v in q):
                for o in NB[c]:
                    if hx[o] in inner:
                        d = X[hx[c]] - X[hx[o]]
                        cosine = min(1.0, abs(np.dot(d, n)) / max(np.linalg.norm(d), 1e-300))
                        tilt = max(tilt, np.degrees(np.arccos(cosine)))
            rows[bool(trans[h])].append((tilt, sj[h]))
    print(f"## {path}: {len(H)} hexes, {int((region == 1).sum())} buffer hexes")
    print("| buffer hexes on | hexes | leg tilt deg p50 p90 p99 | SJ p1 p10 p50 |")
    print("|---|---:|---|---|")
    for t in (False, True):
        a = np.array(rows[t]).reshape(-1, 2)
        name = "template faces" if t else "plain faces"
        if len(a) == 0:
            print(f"| {name} | 0 | | |")
            continue
        tp = " ".join(f"{x:.1f}" for x in np.percentile(a[:, 0], [50, 90, 99]))
        sp = " ".join(f"{x:.3f}" for x in np.percentile(a[:, 1], [1, 10, 50]))
        print(f"| {name} | {len(a)} | {tp} | {sp} |")
    print()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    for f in sys.argv[1:]:
        analyse(f)
