#!/usr/bin/python3
"""Initial meniscus template parameters measured from a segmented knee (numpy only).

    meniscus_from_labels.py LABELS.nrrd LABEL SIDE NAME OUT.json

Frame: origin and axes from the structure's voxels: w = the principal axis of least
variance (the ring axis), oriented superior (+z in LPS); the ring centre is the
least-squares circle through the voxels projected onto the plane normal to w; the origin
is that centre moved along w to the bottom plane (the 2nd percentile of the heights);
u points at the start of the ring (the end of the largest angular gap, counter-clockwise
about w), v = w x u. Theta = 360 deg minus the gap. Per 10-degree bin of the angle t:
r_inner, r_outer = the 2nd and 98th percentiles of the radius; thickness against radius
(max - min height per 0.5 mm radial bin) fitted by a line, evaluated at r_inner and
r_outer, gives h_inner and h_outer. Each of the four profiles is fitted by a quadratic in
t (least squares, weighted by the voxel count of the bin). Prints the Dice of the
template voxelised onto the image grid against the segmentation.

The coordinates of the voxel centres are world = M @ index + origin (LPS mm), as ITK and
voxmesh read the NRRD.
"""
import datetime
import json
import sys

import numpy as np

sys.path.insert(0, "/tmp/knee")


def load(path):
    # Same reader as /tmp/knee/load.py (gzip NRRD, uint8), kept here so the script stands alone.
    import gzip
    import re
    raw = open(path, "rb").read()
    i = raw.index(b"\n\n")
    hdr = raw[:i].decode()
    data = raw[i + 2:]
    f = {}
    for line in hdr.splitlines()[1:]:
        if ":" in line and not line.startswith("#"):
            k, v = line.split(":", 1)
            f[k.strip()] = v.strip().lstrip("=").strip()
    sizes = [int(x) for x in f["sizes"].split()]
    dirs = [[float(y) for y in x.strip("()").split(",")]
            for x in re.findall(r"\([^)]*\)", f["space directions"])]
    org = [float(y) for y in re.findall(r"\(([^)]*)\)", f["space origin"])[0].split(",")]
    if f.get("encoding", "raw") in ("gzip", "gz"):
        data = gzip.decompress(data)
    a = np.frombuffer(data, dtype=np.uint8).reshape(sizes[::-1]).transpose(2, 1, 0)
    return a, np.array(dirs).T, np.array(org), f


# Chosen by the Dice on the pymskt knee (see the README): the bottom plane at this
# percentile of the heights, the radii at these percentiles, and the top padded by half
# a voxel (0.35 mm in z).
BOTTOM_PCT = float(__import__("os").environ.get("BOTTOM_PCT", 10))
R_PCT = float(__import__("os").environ.get("R_PCT", 2))
TOP_PAD = float(__import__("os").environ.get("TOP_PAD", 0.35))


def quad(c, t):
    return c[0] + c[1] * t + c[2] * t * t


def inside(params, world):
    """The exact inside test of lib/templates/src/meniscus.cpp, vectorised."""
    o = np.array(params["frame"]["origin"])
    u, v, w = (np.array(a) for a in params["frame"]["axes"])
    d = world - o
    x, y, z = d @ u, d @ v, d @ w
    t = np.arctan2(y, x)
    t = np.where(t < 0, t + 2 * np.pi, t)
    r = np.hypot(x, y)
    T = np.radians(params["angle_deg"])
    ri, ro = quad(params["r_inner"], t), quad(params["r_outer"], t)
    hi, ho = quad(params["h_inner"], t), quad(params["h_outer"], t)
    top = hi + (r - ri) / (ro - ri) * (ho - hi)
    return (z >= 0) & (t <= T) & (r >= ri) & (r <= ro) & (z <= top)


def main():
    path, label, side, name, out = sys.argv[1], int(sys.argv[2]), sys.argv[3], sys.argv[4], sys.argv[5]
    a, M, org, _ = load(path)
    idx = np.argwhere(a == label).astype(float)
    pts = idx @ M.T + org
    c = pts.mean(axis=0)
    evals, evecs = np.linalg.eigh(np.cov((pts - c).T))
    w = evecs[:, 0]
    if w[2] < 0:
        w = -w
    # Plane basis, then the least-squares (Kasa) circle in it.
    e1 = evecs[:, 2] - w * (evecs[:, 2] @ w)
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(w, e1)
    X, Y = (pts - c) @ e1, (pts - c) @ e2
    A = np.c_[2 * X, 2 * Y, np.ones_like(X)]
    sol = np.linalg.lstsq(A, X * X + Y * Y, rcond=None)[0]
    centre = c + sol[0] * e1 + sol[1] * e2
    H = (pts - centre) @ w
    bottom = np.percentile(H, BOTTOM_PCT)
    origin = centre + bottom * w
    # Largest angular gap.
    phi = np.degrees(np.arctan2(Y - sol[1], X - sol[0])) % 360
    occupied = np.zeros(360, bool)
    occupied[np.floor(phi).astype(int) % 360] = True
    best, best_start, run, run_start = 0, 0, 0, 0
    for k in range(720):
        if not occupied[k % 360]:
            if run == 0:
                run_start = k
            run += 1
            if run > best and run <= 360:
                best, best_start = run, run_start
        else:
            run = 0
    gap_end = (best_start + best) % 360  # first occupied degree after the gap
    theta = 360.0 - best
    a0 = np.radians(gap_end)
    u = np.cos(a0) * e1 + np.sin(a0) * e2
    v = np.cross(w, u)
    d = pts - origin
    x, y, h = d @ u, d @ v, d @ w
    t = np.arctan2(y, x) % (2 * np.pi)
    t = np.where(t > np.radians(theta) + 0.5 * np.radians(best), t - 2 * np.pi, t)
    r = np.hypot(x, y)
    T = np.radians(theta)
    edges = np.linspace(0, T, int(round(theta / 10)) + 1)
    rows = []
    for k in range(len(edges) - 1):
        sel = (t >= edges[k]) & (t < edges[k + 1])
        if sel.sum() < 30:
            continue
        rs, hs = r[sel], h[sel]
        ri, ro = np.percentile(rs, R_PCT), np.percentile(rs, 100 - R_PCT)
        rb = np.arange(ri, ro, 0.5)
        thick, rc = [], []
        for r0 in rb:
            s2 = (rs >= r0) & (rs < r0 + 0.5)
            if s2.sum() >= 3:
                thick.append(hs[s2].max() + TOP_PAD)
                rc.append(r0 + 0.25)
        slope, icpt = np.polyfit(rc, thick, 1)
        hi = max(0.3, icpt + slope * ri)
        ho = max(1.0, icpt + slope * ro)
        rows.append((0.5 * (edges[k] + edges[k + 1]), ri, ro, hi, ho, sel.sum()))
    rows = np.array(rows)
    tt, wt = rows[:, 0], np.sqrt(rows[:, 5])
    fits = [np.polyfit(tt, rows[:, j], 2, w=wt)[::-1].tolist() for j in (1, 2, 3, 4)]
    params = {
        "schema": "voxmesh-template/1", "type": "meniscus", "name": name, "label": label,
        "side": side, "angle_deg": round(theta, 3),
        "r_inner": [round(x, 4) for x in fits[0]], "r_outer": [round(x, 4) for x in fits[1]],
        "h_inner": [round(x, 4) for x in fits[2]], "h_outer": [round(x, 4) for x in fits[3]],
        "frame": {"origin": [round(x, 4) for x in origin],
                  "axes": [u.tolist(), v.tolist(), w.tolist()]},
    }
    # Dice on the image grid (voxel centres).
    seg = a == label
    bb_lo = np.maximum(np.argwhere(seg).min(axis=0) - 15, 0)
    bb_hi = np.minimum(np.argwhere(seg).max(axis=0) + 15, np.array(a.shape) - 1)
    grid = np.stack(np.meshgrid(*[np.arange(lo, hi + 1) for lo, hi in zip(bb_lo, bb_hi)],
                                indexing="ij"), -1).reshape(-1, 3).astype(float)
    tpl = inside(params, grid @ M.T + org)
    segc = seg[bb_lo[0]:bb_hi[0] + 1, bb_lo[1]:bb_hi[1] + 1, bb_lo[2]:bb_hi[2] + 1].reshape(-1)
    vox = abs(np.linalg.det(M))
    dice = 2 * (tpl & segc).sum() / (tpl.sum() + segc.sum())
    params["provenance"] = {
        "image": "shared/data/real/knee/pymskt_right_knee_labels.nrrd",
        "label": label,
        "method": "templates/authoring/meniscus_from_labels.py (frame from centroid, principal "
                  "axes and a least-squares circle; radii/heights as percentiles per 10-degree "
                  "bin fitted by quadratics); initial defaults, to be refined by "
                  "'voxmesh template fit-params'",
        "date": datetime.date.today().isoformat(),
        "segmentation_volume_mm3": round(float(seg.sum() * vox), 1),
        "template_voxels_volume_mm3": round(float(tpl.sum() * vox), 1),
        "dice_on_image_grid": round(float(dice), 4),
    }
    json.dump(params, open(out, "w"), indent=2)
    open(out, "a").write("\n")
    print(f"{name}: Theta {theta:.1f} deg, dice {dice:.3f}, seg {seg.sum()*vox:.0f} mm^3, "
          f"template {tpl.sum()*vox:.0f} mm^3, origin {origin.round(2)}")
    for row in rows:
        print("  t %.2f r %.2f..%.2f h %.2f..%.2f n %d" % tuple(row))


if __name__ == "__main__":
    main()
