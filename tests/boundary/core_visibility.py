#!/usr/bin/env python3
"""Can the buffer layer blend away from the core everywhere? (a measurement tool, not part of ctest)

usage: core_visibility.py CORE.vtu [CORE.vtu ...]      (hexgen-mesh ... --stage core -o CORE.vtu)
For every boundary vertex of the core: the corner normals of its boundary quads (cross product of the quad's
two edges at the vertex, outward). A buffer hex stays positive when its top corners move a little along d
exactly when d . n > 0 for those normals. Prints how many vertices the area-averaged normal (the buffer
layer's blending direction) does not see, how many no direction sees (max-min over the exact candidates:
single normals, bisectors of pairs, equal-angle directions of triples), and the worst ones. Needs meshio and
numpy (/usr/bin/python3)."""
import collections
import itertools
import sys

import meshio
import numpy as np

FACES = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]  # outward, VTK order


def best_direction(N):
    cand = list(N) + [N[i] + N[j] for i in range(len(N)) for j in range(i + 1, len(N))]
    for i, j, k in itertools.combinations(range(len(N)), 3):
        M = N[[i, j, k]]
        if abs(np.linalg.det(M)) > 1e-9:
            cand.append(np.linalg.solve(M, np.ones(3)))
    return max((N @ (c / np.linalg.norm(c))).min() for c in cand if np.linalg.norm(c) > 1e-12)


for path in sys.argv[1:]:
    m = meshio.read(path)
    P, H = m.points, m.cells_dict["hexahedron"]
    count, orient = collections.Counter(), {}
    for h in H:
        for f in FACES:
            q = tuple(h[list(f)])
            k = tuple(sorted(q))
            count[k] += 1
            orient[k] = q
    quads = [orient[k] for k, c in count.items() if c == 1]
    at = collections.defaultdict(list)  # vertex -> (corner normal, quad area vector)
    for q in quads:
        area = 0.5 * np.cross(P[q[2]] - P[q[0]], P[q[3]] - P[q[1]])
        for j in range(4):
            v = q[j]
            n = np.cross(P[q[(j + 1) % 4]] - P[v], P[q[(j + 3) % 4]] - P[v])
            at[v].append((n / np.linalg.norm(n), area))
    unseen, blind, worst = 0, 0, []
    for v, L in at.items():
        N = np.array([n for n, _ in L])
        a = sum(x for _, x in L)
        s = (N @ (a / np.linalg.norm(a))).min()
        if s <= 0:
            unseen += 1
            b = best_direction(N)
            blind += b <= 1e-3
            worst.append((s, b, len(L)))
    worst.sort()
    print(f"{path}: {len(quads)} boundary quads, {len(at)} boundary vertices; averaged normal not positive at "
          f"{unseen} ({100.0 * unseen / max(1, len(at)):.1f}%), no positive direction at {blind}")
    for s, b, k in worst[:5]:
        print(f"  averaged normal min n.d {s:+.3f}, best direction {b:+.3f}, {k} quads")
