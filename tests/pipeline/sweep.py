#!/usr/bin/env python3
"""Full sweep of hexgen-mesh over the public models (not part of ctest: minutes, not seconds).

usage: sweep.py HEXGEN_MESH DATA_DIR OUT_DIR [extra hexgen-mesh options...]
(HEXGEN_SWEEP_MODELS=a.obj,b.off runs only those models)
Writes OUT_DIR/<model>.json reports and prints a table: model, ok, hexes, min/mean SJ, Hausdorff (% of
the diagonal), topology match, valid, time. Exit status 0 always (it is a measurement)."""
import json, os, subprocess, sys, time

closed = ["bunny.obj", "igea.ply", "decimated-max.obj", "armadillo.obj", "spot.obj", "fertility.off", "fandisk.obj",
          "joint.off", "anchor_dense.off", "hook.stl", "lever.stl", "part.off", "pinion.off", "cheese.off", "sphere.off",
          "ellipsoid.off", "cube.off", "tetrahedron.off"]
dirty = ["elephant-with-holes.off", "pig.stl", "cow.off", "dragon_vrip_res3.ply", "blobby-shuffled.off", "knot2.off"]

exe, data, out = sys.argv[1], sys.argv[2], sys.argv[3]
if os.environ.get("HEXGEN_SWEEP_MODELS"):  # comma-separated subset, e.g. bunny.obj,sphere.off
    closed, dirty = os.environ["HEXGEN_SWEEP_MODELS"].split(","), []
extra = sys.argv[4:]
os.makedirs(out, exist_ok=True)
print("| model | ok | hexes | min SJ | mean SJ | Hausdorff % | mean dist % | topology | valid | time s |")
print("|---|---|---:|---:|---:|---:|---:|---|---|---:|")
for m in closed + dirty:
    rep = os.path.join(out, m + ".json")
    if os.path.exists(rep):
        os.remove(rep)
    t = time.time()
    try:
        p = subprocess.run([exe, os.path.join(data, m), "-o", os.path.join(out, m + ".vtu"), "--report", rep, "--quiet", "--allow-invalid"] + extra,
                           capture_output=True, text=True, timeout=300)
        rc, err = p.returncode, p.stderr.strip().splitlines()
    except subprocess.TimeoutExpired:
        rc, err = -1, ["timeout"]
    dt = time.time() - t
    if rc == 0 and os.path.exists(rep):
        r = json.load(open(rep))
        q, f = r["quality"]["scaled_jacobian"], r["fidelity"]
        print(f"| {m} | yes | {r['hexes']} | {q['min']:.3f} | {q['mean']:.3f} | {100*f['hausdorff_relative']:.2f} | "
              f"{100*f['mean_distance_relative']:.3f} | {'match' if r['topology_matches'] else 'MISMATCH'} | "
              f"{'yes' if r['valid'] else 'NO'} | {dt:.1f} |", flush=True)
    else:
        msg = (err[-1] if err else "")[:90].replace("|", "/")
        print(f"| {m} | rc={rc} | – | – | – | – | – | {msg} | – | {dt:.1f} |", flush=True)
