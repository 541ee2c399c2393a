#!/usr/bin/env python3
"""Where the Hausdorff distance of a hex mesh comes from (a measurement tool, not part of ctest).

usage: hausdorff_where.py MESH.vtu INPUT_SURFACE [--threshold PCT] [--clusters N]

Samples both sides like the report's fidelity (input: vertices, edge midpoints and centroids of the
triangles; mesh: vertices, edge midpoints and centres of the boundary quads) and prints, per side, the
maximum distance (% of the input's bounding-box diagonal), how many samples lie beyond --threshold (default
1%), and the worst clusters (greedy, radius 2% of the diagonal): centre, worst distance, count. Input-side
clusters are tagged with what is there:
  corner  the worst input vertex of the cluster has an angle deficit above 1 rad (convex corner, cone tip)
  thin    the input's local thickness (inward ray to the opposite sheet) is below 2 x the worst distance
  smooth  neither (a curved region the boundary cuts across)
and whether the point lies outside the mesh (the boundary does not reach it) or inside.
Mesh-side clusters say whether the boundary vertex there lies inside or outside the input."""
import math
import sys

import meshio
import numpy as np
import vtk
from vtk.util import numpy_support as ns


def polydata(points, tris):
    pd = vtk.vtkPolyData()
    p = vtk.vtkPoints()
    p.SetData(ns.numpy_to_vtk(np.ascontiguousarray(points, dtype=np.float64), deep=True))
    pd.SetPoints(p)
    cells = np.hstack([np.full((len(tris), 1), 3, dtype=np.int64), tris.astype(np.int64)]).ravel()
    ca = vtk.vtkCellArray()
    ca.SetCells(len(tris), ns.numpy_to_vtkIdTypeArray(cells, deep=True))
    pd.SetPolys(ca)
    return pd


def locator(pd):
    loc = vtk.vtkStaticCellLocator()
    loc.SetDataSet(pd)
    loc.BuildLocator()
    return loc


def distances(loc, pts):
    out = np.empty(len(pts))
    cp = [0.0, 0.0, 0.0]
    cid, sub, d2 = vtk.reference(0), vtk.reference(0), vtk.reference(0.0)
    cell = vtk.vtkGenericCell()
    for i, x in enumerate(pts):
        loc.FindClosestPoint(list(x), cp, cell, cid, sub, d2)
        out[i] = math.sqrt(float(d2))
    return out


def inside(pd, pts):
    sel = vtk.vtkSelectEnclosedPoints()
    q = vtk.vtkPolyData()
    p = vtk.vtkPoints()
    p.SetData(ns.numpy_to_vtk(np.ascontiguousarray(pts, dtype=np.float64), deep=True))
    q.SetPoints(p)
    sel.SetInputData(q)
    sel.SetSurfaceData(pd)
    sel.SetTolerance(1e-6)
    sel.Update()
    return np.array([sel.IsInside(i) for i in range(len(pts))], dtype=bool)


def tri_samples(P, T):
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    return np.vstack([P, (a + b) / 2, (b + c) / 2, (c + a) / 2, (a + b + c) / 3])


def angle_deficit(P, T):
    d = np.full(len(P), 2 * math.pi)
    for k in range(3):
        i, j, l = T[:, k], T[:, (k + 1) % 3], T[:, (k + 2) % 3]
        u, v = P[j] - P[i], P[l] - P[i]
        cosang = np.einsum("ij,ij->i", u, v) / (np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1) + 1e-300)
        np.subtract.at(d, i, np.arccos(np.clip(cosang, -1, 1)))
    return d


def thickness(pd, loc_obb, P, T, pts, diag):
    """Distance along the inward normal of the nearest triangle to the next surface crossing."""
    n = np.cross(P[T[:, 1]] - P[T[:, 0]], P[T[:, 2]] - P[T[:, 0]])
    n /= np.linalg.norm(n, axis=1)[:, None] + 1e-300
    sloc = locator(pd)
    out = []
    cp = [0.0, 0.0, 0.0]
    cid, sub, d2 = vtk.reference(0), vtk.reference(0), vtk.reference(0.0)
    cell = vtk.vtkGenericCell()
    for x in pts:
        sloc.FindClosestPoint(list(x), cp, cell, cid, sub, d2)
        nn = n[int(cid)]
        s = np.array(cp) - 1e-6 * diag * nn
        e = s - diag * nn
        hits = vtk.vtkPoints()
        loc_obb.IntersectWithLine(list(s), list(e), hits, None)
        best = math.inf
        for h in range(hits.GetNumberOfPoints()):
            best = min(best, float(np.linalg.norm(np.array(hits.GetPoint(h)) - s)))
        out.append(best)
    return np.array(out)


def clusters(pts, d, radius, nmax, thr):
    order = np.argsort(-d)
    taken = np.zeros(len(pts), dtype=bool)
    out = []
    for i in order:
        if d[i] < thr or len(out) >= nmax:
            break
        if taken[i]:
            continue
        near = (np.linalg.norm(pts - pts[i], axis=1) < radius) & (d >= thr) & ~taken
        taken |= near
        out.append((i, int(near.sum())))
    return out


def main():
    args = sys.argv[1:]
    if len(args) < 2:
        print(__doc__)
        sys.exit(2)
    thr_pct, ncl = 1.0, 6
    if "--threshold" in args:
        k = args.index("--threshold")
        thr_pct = float(args[k + 1])
        del args[k:k + 2]
    if "--clusters" in args:
        k = args.index("--clusters")
        ncl = int(args[k + 1])
        del args[k:k + 2]
    m = meshio.read(args[0])
    s = meshio.read(args[1])
    SP = np.asarray(s.points, dtype=np.float64)
    ST = np.vstack([c.data for c in s.cells if c.type == "triangle"]).astype(np.int64)
    used = np.unique(ST)
    diag = float(np.linalg.norm(SP[used].max(0) - SP[used].min(0)))
    MP = np.asarray(m.points, dtype=np.float64)
    H = np.vstack([c.data for c in m.cells if c.type == "hexahedron"]).astype(np.int64)
    faces = [(0, 3, 2, 1), (4, 5, 6, 7), (0, 1, 5, 4), (1, 2, 6, 5), (2, 3, 7, 6), (3, 0, 4, 7)]
    F = np.vstack([H[:, list(f)] for f in faces])
    key = np.sort(F, axis=1)
    _, inv, cnt = np.unique(key, axis=0, return_inverse=True, return_counts=True)
    Q = F[cnt[inv.ravel()] == 1]
    MT = np.vstack([Q[:, [0, 1, 2]], Q[:, [0, 2, 3]]])
    spd, mpd = polydata(SP, ST), polydata(MP, MT)
    sloc, mloc = locator(spd), locator(mpd)
    a, b, c, d4 = MP[Q[:, 0]], MP[Q[:, 1]], MP[Q[:, 2]], MP[Q[:, 3]]
    msamp = np.vstack([MP[np.unique(Q)], (a + b) / 2, (b + c) / 2, (c + d4) / 2, (d4 + a) / 2, (a + b + c + d4) / 4])
    ssamp = tri_samples(SP, ST)
    ssamp = ssamp[np.r_[np.isin(np.arange(len(SP)), used), np.ones(len(ssamp) - len(SP), dtype=bool)]]
    dm = distances(sloc, msamp)
    ds = distances(mloc, ssamp)
    thr = thr_pct / 100 * diag
    print(f"mesh {args[0]}: {len(H)} hexes, {len(Q)} boundary quads; input {args[1]}: {len(ST)} triangles, diagonal {diag:.6g}")
    print(f"surface->mesh max {100 * ds.max() / diag:.3f}%  ({int((ds > thr).sum())} of {len(ds)} samples beyond {thr_pct}%)")
    nv = len(np.unique(Q))
    print(f"mesh->surface max {100 * dm.max() / diag:.3f}%  ({int((dm > thr).sum())} of {len(dm)} samples beyond {thr_pct}%); "
          f"at boundary vertices max {100 * dm[:nv].max() / diag:.3f}% ({int((dm[:nv] > thr).sum())} of {nv} beyond)")
    dominant = "surface->mesh (input not reached)" if ds.max() >= dm.max() else "mesh->surface (boundary off the input)"
    print(f"dominant side: {dominant}")
    obb = vtk.vtkOBBTree()
    obb.SetDataSet(spd)
    obb.BuildLocator()
    defic = angle_deficit(SP, ST)
    cl = clusters(ssamp, ds, 0.02 * diag, ncl, 0.5 * thr)
    if cl:
        pts = np.array([ssamp[i] for i, _ in cl])
        outside_mesh = ~inside(mpd, pts)
        th = thickness(spd, obb, SP, ST, pts, diag)
        print("surface->mesh clusters (centre, worst %, samples >= half the threshold, kind, reached?):")
        for k, (i, n) in enumerate(cl):
            x = ssamp[i]
            vi = used[np.argmin(np.linalg.norm(SP[used] - x, axis=1))]
            near_v = np.linalg.norm(SP[used] - x, axis=1) < 0.02 * diag
            kind = "corner" if defic[used][near_v].max(initial=0) > 1.0 else ("thin" if th[k] < 2 * ds[i] else "smooth")
            print(f"  ({x[0]:.5g}, {x[1]:.5g}, {x[2]:.5g})  {100 * ds[i] / diag:.3f}%  n={n}  {kind} "
                  f"(thickness {100 * th[k] / diag:.2f}%, max deficit {defic[used][near_v].max(initial=0):.2f})  "
                  f"{'outside the mesh' if outside_mesh[k] else 'inside the mesh'}")
    cl = clusters(msamp, dm, 0.02 * diag, ncl, 0.5 * thr)
    if cl:
        pts = np.array([msamp[i] for i, _ in cl])
        ins = inside(spd, pts)
        print("mesh->surface clusters (centre, worst %, samples, where):")
        for k, (i, n) in enumerate(cl):
            x = msamp[i]
            print(f"  ({x[0]:.5g}, {x[1]:.5g}, {x[2]:.5g})  {100 * dm[i] / diag:.3f}%  n={n}  "
                  f"{'inside the input' if ins[k] else 'outside the input'}")


if __name__ == "__main__":
    main()
