#!/usr/bin/python3
"""Cross-check of `slvnav evaluate` (ATE and RPE) against an independent numpy implementation written here.

    check_trajectory_metrics.py SLVNAV ESTIMATE.tum REFERENCE.csv SENSOR_TO_BODY WORKDIR

ESTIMATE is a TUM trajectory recorded by slvnav (t[s] tx ty tz qx qy qz qw of C_bw), REFERENCE an OpenVINS
vicon2gt ground truth (#time(ns),px,py,pz,qw,qx,qy,qz,...) of the sensor frame S, whose body frame is
C_bw = C_sw C_sb^T with SENSOR_TO_BODY the row-major C_sb (9 comma-separated numbers), as mocap_csv reads it.
For several flag sets the program's summary.json must equal what this file computes from the two files alone:
its own parsing, association (slerp of quaternions), alignments (Kabsch / Umeyama through numpy's SVD, yaw from
the horizontal cross and dot sums), statistics and RPE (the rpg_trajectory_evaluation end rule written as an
argmin over 4x4 homogeneous transforms of the aligned estimate). Exit 0 when every number agrees to 1e-8
(relative, or absolute for values below 1), 1 otherwise, 77 when numpy is missing.
"""
import json
import os
import subprocess
import sys

try:
    import numpy as np
except ImportError:
    print("numpy is not available for " + sys.executable + "; skipped")
    sys.exit(77)

TOL = 1e-8


def quat_to_dcm(w, x, y, z):
    n = np.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def dcm_to_quat(C):
    """Hamilton (w, x, y, z) of a rotation matrix (Shepperd's choice of the largest component)."""
    tr = np.trace(C)
    cands = [tr, C[0, 0], C[1, 1], C[2, 2]]
    k = int(np.argmax(cands))
    if k == 0:
        w = 0.5 * np.sqrt(1 + tr)
        return np.array([w, (C[2, 1] - C[1, 2]) / (4 * w), (C[0, 2] - C[2, 0]) / (4 * w), (C[1, 0] - C[0, 1]) / (4 * w)])
    i, j, l = [(0, 1, 2), (1, 2, 0), (2, 0, 1)][k - 1]
    v = np.zeros(3)
    v[i] = 0.5 * np.sqrt(1 + C[i, i] - C[j, j] - C[l, l])
    v[j] = (C[i, j] + C[j, i]) / (4 * v[i])
    v[l] = (C[i, l] + C[l, i]) / (4 * v[i])
    w = (C[l, j] - C[j, l]) / (4 * v[i])
    return np.array([w, v[0], v[1], v[2]])


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return np.array([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2])


def slerp(Ca, Cb, s):
    """Ca rotated towards Cb by the fraction s of the shortest rotation between them."""
    qa, qb = dcm_to_quat(Ca), dcm_to_quat(Cb)
    qa_inv = np.array([qa[0], -qa[1], -qa[2], -qa[3]])
    d = quat_mul(qa_inv, qb)
    if d[0] < 0:
        d = -d
    angle = 2 * np.arctan2(np.linalg.norm(d[1:]), d[0])
    if angle == 0:
        return Ca
    axis = d[1:] / np.linalg.norm(d[1:])
    h = 0.5 * s * angle
    return Ca @ quat_to_dcm(np.cos(h), *(np.sin(h) * axis))


def angle_deg(C):
    """Rotation angle of C, accurate near 0 (atan2 of the sine and cosine parts, not arccos)."""
    v = np.array([C[2, 1] - C[1, 2], C[0, 2] - C[2, 0], C[1, 0] - C[0, 1]])
    return np.degrees(np.arctan2(0.5 * np.linalg.norm(v), 0.5 * (np.trace(C) - 1)))


def seconds_to_ns(text):
    whole, _, frac = text.partition(".")
    frac = (frac + "000000000")[:9]  # the file has at most 9 decimals
    return int(whole) * 1000000000 + int(frac)


def read_tum(path):
    t, p, C = [], [], []
    for line in open(path):
        if not line.strip() or line.startswith("#"):
            continue
        f = line.split()
        t.append(seconds_to_ns(f[0]))
        p.append([float(x) for x in f[1:4]])
        qx, qy, qz, qw = (float(x) for x in f[4:8])
        C.append(quat_to_dcm(qw, qx, qy, qz))
    return np.array(t), np.array(p), np.array(C)


def read_vicon2gt(path, C_sb):
    t, p, C = [], [], []
    for line in open(path):
        if not line.strip() or line.startswith("#"):
            continue
        f = line.split(",")
        t.append(int(f[0]))
        p.append([float(x) for x in f[1:4]])
        qw, qx, qy, qz = (float(x) for x in f[4:8])
        C.append(quat_to_dcm(qw, qx, qy, qz) @ C_sb.T)
    t = np.array(t)
    assert np.all(np.diff(t) > 0), "the reference's times must increase (the reader would skip rows)"
    return t, np.array(p), np.array(C)


def associate(est, ref):
    """Each estimate inside the reference's span with the reference at its time."""
    te, pe, Ce = est
    tr, pr, Cr = ref
    pairs = []
    for k in range(len(te)):
        t = te[k]
        if t < tr[0] or t > tr[-1]:
            continue
        j = int(np.searchsorted(tr, t, side="left"))
        if tr[j] == t:
            p, C = pr[j], Cr[j]
        else:
            a, b = j - 1, j
            s = float(t - tr[a]) / float(tr[b] - tr[a])
            p = pr[a] + s * (pr[b] - pr[a])
            C = slerp(Cr[a], Cr[b], s)
        pairs.append((t, pe[k], Ce[k], p, C))
    t = np.array([x[0] for x in pairs])
    return t, np.array([x[1] for x in pairs]), np.array([x[2] for x in pairs]), np.array([x[3] for x in pairs]), \
        np.array([x[4] for x in pairs])


def window(t, first_poses, first_s):
    n = len(t)
    if first_poses > 0:
        n = min(n, first_poses)
    if first_s > 0:
        n = min(n, int(np.sum(t <= t[0] + int(round(first_s * 1e9)))))
    return n


def alignment(kind, pe, Ce, pr, Cr, n):
    """(scale, R, t) with p' = scale R p + t mapping the estimate onto the reference, from the first n pairs."""
    if kind == "none":
        return 1.0, np.eye(3), np.zeros(3)
    if kind == "first_pose":
        R = Cr[0] @ Ce[0].T
        return 1.0, R, pr[0] - R @ pe[0]
    x, y = pe[:n], pr[:n]
    xc, yc = x - x.mean(axis=0), y - y.mean(axis=0)
    if kind == "posyaw":
        cross = np.sum(xc[:, 0] * yc[:, 1] - xc[:, 1] * yc[:, 0])
        dot = np.sum(xc[:, 0] * yc[:, 0] + xc[:, 1] * yc[:, 1])
        th = np.arctan2(cross, dot)
        R = np.array([[np.cos(th), -np.sin(th), 0], [np.sin(th), np.cos(th), 0], [0, 0, 1]])
        return 1.0, R, y.mean(axis=0) - R @ x.mean(axis=0)
    H = xc.T @ yc  # Kabsch: R = V diag(1, 1, d) U^T from H = U S V^T
    U, S, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    D = np.diag([1.0, 1.0, d])
    R = Vt.T @ D @ U.T
    scale = 1.0
    if kind == "sim3":
        scale = np.sum(S * np.diag(D)) / np.sum(xc * xc)
    return scale, R, y.mean(axis=0) - scale * R @ x.mean(axis=0)


def stats(e):
    e = np.asarray(e, dtype=float)
    if len(e) == 0:
        return {"count": 0}
    return {"rmse": float(np.sqrt(np.mean(e * e))), "mean": float(np.mean(e)), "median": float(np.median(e)),
            "max": float(np.max(e)), "count": len(e)}


def homogeneous(C, p):
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = C, p
    return T


def expected(pairs, flags):
    t, pe, Ce, pr, Cr = pairs
    out = {"pairs": len(t), "ate": {}}
    n = window(t, flags["align_first_poses"], flags["align_first_s"])
    aligned = {}
    for kind in flags["alignment"]:
        s, R, tr = alignment(kind, pe, Ce, pr, Cr, n)
        pa = (s * (R @ pe.T)).T + tr
        Ca = np.einsum("ij,kjl->kil", R, Ce)
        aligned[kind] = (s, pa, Ca)
        out["ate"][kind] = {
            "translation_m": stats(np.linalg.norm(pr - pa, axis=1)),
            "rotation_deg": stats([angle_deg(Ca[k] @ Cr[k].T) for k in range(len(t))]),
            "pairs_aligned": 0 if kind == "none" else n,
            "transform": {"scale": s, "R": R.tolist(), "t_m": tr.tolist()}}
    # RPE on the estimate aligned by the headline alignment (any rigid part cancels; its scale does not).
    s, pa, Ca = aligned[flags["alignment"][0]]
    D = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pr, axis=0), axis=1))])
    lengths = flags["rpe_lengths_m"] or [np.trunc(f * D[-1] * 100.0) / 100.0 for f in flags["rpe_length_fractions"]]
    rows = []
    for d in lengths:
        et, ep, er = [], [], []
        for i in range(len(t)):
            miss = np.abs(D[i:] - (D[i] + d))
            j = i + int(np.argmin(miss))  # the first of equally close ends
            if not miss[j - i] < 0.2 * d:
                continue
            dT_est = np.linalg.inv(homogeneous(Ca[i], pa[i])) @ homogeneous(Ca[j], pa[j])
            dT_ref = np.linalg.inv(homogeneous(Cr[i], pr[i])) @ homogeneous(Cr[j], pr[j])
            E = np.linalg.inv(dT_ref) @ dT_est
            et.append(np.linalg.norm(E[:3, 3]))
            ep.append(100.0 * et[-1] / d)
            er.append(angle_deg(E[:3, :3]))
        rows.append({"length_m": d, "translation_m": stats(et), "translation_percent": stats(ep),
                     "rotation_deg": stats(er)})
    out["rpe"] = {"path_length_m": D[-1], "scale": s, "lengths": rows}
    return out


def compare(want, got, where, problems):
    if isinstance(want, dict):
        for k, v in want.items():
            if k not in got:
                problems.append(where + "." + k + ": missing in summary.json")
            else:
                compare(v, got[k], where + "." + k, problems)
    elif isinstance(want, list):
        if len(want) != len(got):
            problems.append("%s: %d entries, summary.json has %d" % (where, len(want), len(got)))
        for k, (a, b) in enumerate(zip(want, got)):
            compare(a, b, "%s[%d]" % (where, k), problems)
    else:
        a, b = float(want), float(got)
        if not abs(a - b) <= TOL * max(1.0, abs(a)):
            problems.append("%s: numpy %.17g, slvnav %.17g" % (where, a, b))


def main():
    exe, estimate, reference, sensor_to_body, work = sys.argv[1:6]
    C_sb = np.array([float(x) for x in sensor_to_body.split(",")]).reshape(3, 3)
    pairs = associate(read_tum(estimate), read_vicon2gt(reference, C_sb))
    defaults = {"alignment": ["none", "posyaw", "se3"], "align_first_poses": 0, "align_first_s": 0.0,
                "rpe_lengths_m": [], "rpe_length_fractions": [0.1, 0.2, 0.3, 0.4, 0.5]}
    cases = [
        ({}, []),
        ({"alignment": ["none", "first_pose", "posyaw", "se3", "sim3"]},
         ["--alignment", "none,first_pose,posyaw,se3,sim3"]),
        ({"alignment": ["sim3", "se3"], "align_first_s": 20.0, "rpe_lengths_m": [1.0, 5.0, 10.0]},
         ["--alignment", "sim3,se3", "--align-first-s", "20", "--rpe-lengths-m", "1,5,10"]),
        ({"alignment": ["posyaw", "se3"], "align_first_poses": 50, "rpe_length_fractions": [0.05, 0.25]},
         ["--alignment", "posyaw,se3", "--align-first-poses", "50", "--rpe-length-fractions", "0.05,0.25"]),
    ]
    problems = []
    for k, (options, args) in enumerate(cases):
        flags = dict(defaults, **options)
        out = os.path.join(work, "case_%d" % k)
        cmd = [exe, "evaluate", estimate, reference, "--reference-format", "vicon2gt", "--reference-sensor-to-body",
               sensor_to_body, "--quiet", "--out", out] + args
        run = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, universal_newlines=True)
        if run.returncode != 0:
            problems.append("case %d: %s exited %d:\n%s" % (k, " ".join(cmd), run.returncode, run.stdout))
            continue
        with open(os.path.join(out, "summary.json")) as f:
            got = json.load(f)["methods"]["estimate"]["trajectory_metrics"]
        want = expected(pairs, flags)
        before = len(problems)
        compare(want, got, "case %d" % k, problems)
        print("case %d (%s): %d pairs, %d alignments, %d RPE lengths: %s" %
              (k, " ".join(args) or "defaults", want["pairs"], len(want["ate"]), len(want["rpe"]["lengths"]),
               "agrees" if len(problems) == before else "DIFFERS"))
    for p in problems[:40]:
        print(p)
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
