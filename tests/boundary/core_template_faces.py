#!/usr/bin/env python3
"""How big are the core boundary quads that transition templates put there? (a measurement tool, not part of ctest)

usage: core_template_faces.py CORE.vtu [CORE.vtu ...]     (hexgen-mesh ... --stage core -o CORE.vtu)
Every boundary quad of the core is a face of a plain hex or of a 2-refinement template hex ("transition" cell
data). A buffer hex is built on each quad, about as tall as the clearance at its vertices, which follows the
cell size of the level; a quad whose shortest edge is a small fraction of its level's cell edge gives a tall,
thin buffer hex that folds when the projection moves its top sideways. Prints, for plain and template quads:
count, percentiles of (shortest edge / median edge of the plain hexes of the same level) and of the quad's
scaled Jacobian (min over its corners of the sine of the corner angle, against the quad's mean normal).
Needs meshio and numpy (/usr/bin/python3)."""
import sys

import meshio
import numpy as np

FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]  # outward, VTK order


def analyse(path):
    m = meshio.read(path)
    H = np.concatenate([c.data for c in m.cells if c.type == "hexahedron"])
    X = m.points
    cd = {k: np.concatenate([np.asarray(a).ravel() for a in v]) for k, v in m.cell_data.items()}
    if "transition" not in cd or "level" not in cd:
        print(f"## {path}: no 'transition' / 'level' cell data (write the core with --stage core)")
        return
    trans, level = cd["transition"] != 0, cd["level"]
    count = {}
    for hx in H:
        for f in FACES:
            k = tuple(sorted(hx[list(f)]))
            count[k] = count.get(k, 0) + 1
    edge = {}
    for lev in np.unique(level):
        sel = (level == lev) & ~trans
        if sel.any():
            edge[lev] = float(np.median(np.linalg.norm(X[H[sel][:, 0]] - X[H[sel][:, 1]], axis=1)))
    ratio = {False: [], True: []}
    qsj = {False: [], True: []}
    for h, hx in enumerate(H):
        for f in FACES:
            q = hx[list(f)]
            if count[tuple(sorted(q))] != 1:
                continue
            P = X[q]
            e = np.linalg.norm(P - np.roll(P, 1, 0), axis=1)
            n = np.cross(P[2] - P[0], P[3] - P[1])
            n /= max(np.linalg.norm(n), 1e-300)
            s = min(np.dot(np.cross(P[(i + 1) % 4] - P[i], P[(i - 1) % 4] - P[i]), n) /
                    max(e[(i + 1) % 4] * e[i], 1e-300) for i in range(4))
            ratio[bool(trans[h])].append(e.min() / edge.get(level[h], np.nan))
            qsj[bool(trans[h])].append(s)
    print(f"## {path}: {len(H)} hexes")
    print("| faces of | quads | shortest edge / level edge p1 p5 p25 p50 | quad SJ p1 p5 p50 |")
    print("|---|---:|---|---|")
    for t in (False, True):
        r, s = np.array(ratio[t]), np.array(qsj[t])
        if len(r) == 0:
            print(f"| {'templates' if t else 'plain hexes'} | 0 | | |")
            continue
        rp = " ".join(f"{x:.3f}" for x in np.nanpercentile(r, [1, 5, 25, 50]))
        sp = " ".join(f"{x:.3f}" for x in np.percentile(s, [1, 5, 50]))
        print(f"| {'templates' if t else 'plain hexes'} | {len(r)} | {rp} | {sp} |")
    print()


if __name__ == "__main__":
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    for f in sys.argv[1:]:
        analyse(f)
