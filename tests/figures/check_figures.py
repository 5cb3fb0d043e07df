#!/usr/bin/env python3
"""Test of engine/scripts/slvnav_plot.py, run by ctest under Debian's /usr/bin/python3.

    check_figures.py SCRIPT FIXTURE_FOLDER

FIXTURE_FOLDER (tests/figures/data/paper_run) is a subsampled `slvnav compare config/paper/compare.yaml` output
(see data/make_fixture.py). Each case copies it into a temporary folder, damages it where the case says, runs the
script in a subprocess and checks the PNGs it writes (signature, size in pixels, not blank; a one-line Title and
the run id in the Description of the PNG text metadata) and its exit status and messages. Exit 0 when every case passes, 1 otherwise, 77 (ctest SKIP_RETURN_CODE) when matplotlib is missing.
"""

import os
import shutil
import struct
import subprocess
import sys
import tempfile
import time

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg
    from PIL import Image  # a dependency of Debian's python3-matplotlib: reads the PNG text metadata
except ImportError as exc:
    print("SKIP: %s (install python3-matplotlib and python3-numpy)" % exc)
    sys.exit(77)

SCRIPT, FIXTURE = sys.argv[1], sys.argv[2]
with open(os.path.join(FIXTURE, "summary.json")) as _f:
    import json as _json

    _SUMMARY = _json.load(_f)
# What identifies the run, which must be in every PNG's metadata and no longer in its drawn title.
RUN_ID = ["seed %s" % _SUMMARY["seed"], _SUMMARY["config_hash"], _SUMMARY["config_file"]]
FAILED = []
PASSED = []


def check(cond, what):
    (PASSED if cond else FAILED).append(what)
    if not cond:
        print("FAIL: %s" % what)


def run(folder, *args):
    p = subprocess.run([sys.executable, SCRIPT, folder] + list(args), capture_output=True, text=True, timeout=120)
    return p.returncode, p.stdout, p.stderr


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    if head[:8] != b"\x89PNG\r\n\x1a\n" or head[12:16] != b"IHDR":
        return None
    return struct.unpack(">II", head[16:24])


def png_text(path):
    with Image.open(path) as im:
        return dict(im.text)


def check_metadata(path):
    """The title is one line saying what the figure is; the run id is in the metadata (Description)."""
    name = os.path.basename(path)
    text = png_text(path)
    title = text.get("Title", "")
    check(title.strip() != "" and "\n" not in title, "%s: one-line title (%r)" % (name, title))
    check(not any(r in title for r in RUN_ID), "%s: no run id in the title (%r)" % (name, title))
    desc = text.get("Description", "")
    check(all(r in desc for r in RUN_ID), "%s: run id %s in the metadata Description (%r)" % (name, RUN_ID, desc))


def check_png(path, min_w=1200, min_h=800):
    name = os.path.basename(path)
    if not os.path.isfile(path):
        check(False, "%s exists" % name)
        return
    size = png_size(path)
    check(size is not None, "%s is a PNG" % name)
    if size is None:
        return
    w, h = size
    # 150 dpi on figures of at least 8 x 5.5 inches.
    check(w >= min_w and h >= min_h, "%s is %dx%d px (>= %dx%d)" % (name, w, h, min_w, min_h))
    img = mpimg.imread(path)[..., :3]
    white = np.all(img > 0.97, axis=-1)
    # A figure with axes, lines and text covers several percent of the canvas; a blank or text-only one does not.
    inked = 1.0 - float(white.mean())
    check(inked > 0.03, "%s has content (%.1f %% of pixels not white)" % (name, 100 * inked))
    coloured = np.ptp(img, axis=-1) > 0.25  # saturated pixels: the method colours, not black text or grey grid
    check(float(coloured.mean()) > 0.0005, "%s has coloured data (%.2f %%)" % (name, 100 * float(coloured.mean())))
    check_metadata(path)


def fresh_copy(tmp, name):
    dst = os.path.join(tmp, name)
    shutil.copytree(FIXTURE, dst)
    return dst


def case_full(tmp):
    folder = fresh_copy(tmp, "full")
    t0 = time.time()
    rc, out, err = run(folder)
    dt = time.time() - t0
    check(rc == 0, "full fixture: exit 0 (got %d; stderr: %s)" % (rc, err.strip()[-400:]))
    figs = os.path.join(folder, "figures")
    expected = ["fig6_single_systems.png", "fig7_filters.png", "fig5_mean_rmse.png", "trajectory_topdown.png",
                "trajectory_metrics.png", "noise_kf.png", "innovations_kf.png", "nees_kf.png",
                "noise_beta_matrix.png", "innovations_beta_matrix.png", "nees_beta_matrix.png"]
    for e in expected:
        check_png(os.path.join(figs, e))
        check(os.path.join(figs, e) in out.split(), "full fixture: %s listed on stdout" % e)
    check(sorted(os.listdir(figs)) == sorted(expected), "full fixture: exactly the expected files (%s)"
          % sorted(os.listdir(figs)))
    check(dt < 60, "full fixture: finished in %.1f s" % dt)
    check(err.strip() == "", "full fixture: no notes on stderr (%s)" % err.strip()[-400:])
    title = png_text(os.path.join(figs, "trajectory_topdown.png")).get("Title", "")
    check("top-down" in title.lower(), "trajectory_topdown.png: its title says what it is (%r)" % title)


def case_trajectory_metrics(tmp):
    """summary.json with ATE/RPE blocks as output.cpp writes them (one method's sim3 refused, one RPE length without
    pairs, one method without metrics): trajectory_metrics.png is drawn from the methods that have them."""
    import json

    folder = fresh_copy(tmp, "metrics")
    path = os.path.join(folder, "summary.json")
    summary = json.load(open(path))
    summary["trajectory_metrics_options"] = {"alignment": ["none", "se3", "sim3"]}

    def stats(v):
        return {"rmse": v, "mean": 0.8 * v, "median": 0.7 * v, "max": 3 * v, "count": 100}

    for k, name in enumerate(["ins_only", "kf", "beta_matrix"]):
        scale = 10.0 ** (2 - k)  # spans decades: log axes
        ate = {a: {"translation_m": stats(scale * f), "rotation_deg": stats(0.1 * scale * f), "pairs_aligned": 100}
               for a, f in (("none", 1.0), ("se3", 0.5), ("sim3", 0.4))}
        if name == "kf":
            ate["sim3"] = {"refused": "alignment sim3: ..."}
        lengths = [{"length_m": d, "translation_m": stats(scale * d / 100), "translation_percent": stats(scale),
                    "rotation_deg": stats(0.01 * scale * d)} for d in (10.0, 20.0)]
        lengths.append({"length_m": 400.0, "translation_m": {"count": 0}, "translation_percent": {"count": 0},
                        "rotation_deg": {"count": 0}})
        summary["methods"][name]["trajectory_metrics"] = {"pairs": 100, "duration_s": 10.0, "ate": ate,
                                                          "rpe": {"path_length_m": 50.0, "lengths": lengths}}
    json.dump(summary, open(path, "w"))
    rc, out, err = run(folder)
    check(rc == 0, "trajectory metrics: exit 0 (got %d; stderr: %s)" % (rc, err.strip()[-400:]))
    png = os.path.join(folder, "figures", "trajectory_metrics.png")
    check(png in out.split(), "trajectory metrics: trajectory_metrics.png listed on stdout")
    check_png(png)


def case_not_slvnav(tmp):
    empty = os.path.join(tmp, "not_slvnav")
    os.makedirs(empty)
    with open(os.path.join(empty, "notes.txt"), "w") as f:
        f.write("hello\n")
    rc, out, err = run(empty)
    check(rc != 0, "folder without summary.json: non-zero exit (got %d)" % rc)
    check("not a slvnav output folder" in err, "folder without summary.json: message (%s)" % err.strip())
    check(not os.path.exists(os.path.join(empty, "figures")), "folder without summary.json: no figures/ made")

    bad = os.path.join(tmp, "bad_summary")
    os.makedirs(bad)
    with open(os.path.join(bad, "summary.json"), "w") as f:
        f.write('{"seed": 1}\n')
    rc, out, err = run(bad)
    check(rc != 0 and "not a slvnav output folder" in err and '"methods"' in err,
          "summary.json without methods: non-zero exit with message (rc %d, %s)" % (rc, err.strip()))

    rc, out, err = run(os.path.join(tmp, "does_not_exist"))
    check(rc != 0 and "not a slvnav output folder" in err, "missing folder: non-zero exit with message")


def case_damaged(tmp):
    """No updates.csv for one filtered method, a header-only errors.csv, NaN, a truncated line, a long name."""
    folder = fresh_copy(tmp, "damaged")
    os.remove(os.path.join(folder, "beta_matrix", "updates.csv"))
    with open(os.path.join(folder, "slv_only", "errors.csv")) as f:
        header = f.readline()
    with open(os.path.join(folder, "slv_only", "errors.csv"), "w") as f:
        f.write(header)
    path = os.path.join(folder, "kf", "errors.csv")
    with open(path) as f:
        lines = f.read().splitlines()
    for i in range(3, 9):
        cells = lines[i].split(",")
        cells[1] = "nan"
        cells[4] = ""
        lines[i] = ",".join(cells)
    lines[-1] = lines[-1][: len(lines[-1]) // 2]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")
    long_name = "adaptive_sage_husa_with_a_forgetting_factor_matrix_" * 3 + "end"
    shutil.copytree(os.path.join(folder, "kf"), os.path.join(folder, long_name))
    import json

    with open(os.path.join(folder, "summary.json")) as f:
        summary = json.load(f)
    summary["methods"][long_name] = dict(summary["methods"]["kf"])
    summary["methods"]["kf"]["metrics"]["roll"]["rmse"] = None  # nlohmann-json writes NaN as null
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump(summary, f)
    rc, out, err = run(folder)
    check(rc == 0, "damaged fixture: exit 0 (got %d; stderr: %s)" % (rc, err.strip()[-600:]))
    figs = os.path.join(folder, "figures")
    for e in ["fig6_single_systems.png", "fig7_filters.png", "fig5_mean_rmse.png", "noise_kf.png",
              "nees_beta_matrix.png"]:
        check_png(os.path.join(figs, e))
    check(not os.path.exists(os.path.join(figs, "noise_beta_matrix.png")),
          "damaged fixture: no noise figure for a method without updates.csv")
    check("beta_matrix: no updates.csv data" in err, "damaged fixture: note about the missing updates.csv")
    long_pngs = [p for p in os.listdir(figs) if p.startswith("noise_adaptive")]
    check(len(long_pngs) == 1 and len(long_pngs[0]) < 160, "damaged fixture: long name gives one short file name %s"
          % long_pngs)
    if long_pngs:
        check_png(os.path.join(figs, long_pngs[0]))


def case_selection(tmp):
    folder = fresh_copy(tmp, "single")
    rc, out, err = run(folder, "--methods", "kf", "--out", os.path.join(tmp, "single_figs"))
    check(rc == 0, "--methods kf: exit 0 (got %d; %s)" % (rc, err.strip()[-300:]))
    figs = os.path.join(tmp, "single_figs")
    made = sorted(os.listdir(figs)) if os.path.isdir(figs) else []
    check(made == sorted(["fig7_filters.png", "fig5_mean_rmse.png", "trajectory_topdown.png", "trajectory_metrics.png",
                          "noise_kf.png", "innovations_kf.png", "nees_kf.png"]),
          "--methods kf: only the kf figures (%s)" % made)
    check("fig6_single_systems.png not written" in err, "--methods kf: says why fig6 is missing")
    for p in made:
        check_png(os.path.join(figs, p))
    rc, out, err = run(folder, "--methods", "kf,nope")
    check(rc == 2 and "unknown method" in err and "nope" in err, "--methods with an unknown name: exit 2, named")


def case_topdown_missing(tmp):
    """No reference.csv: no top-down figure, and a note; a method without trajectory.csv is left out with a note."""
    folder = fresh_copy(tmp, "no_reference")
    os.remove(os.path.join(folder, "reference.csv"))
    rc, out, err = run(folder)
    check(rc == 0, "no reference.csv: exit 0 (got %d; %s)" % (rc, err.strip()[-300:]))
    check(not os.path.exists(os.path.join(folder, "figures", "trajectory_topdown.png")),
          "no reference.csv: no trajectory_topdown.png")
    check("no reference.csv" in err and "trajectory_topdown.png not written" in err,
          "no reference.csv: says why (%s)" % err.strip())
    folder = fresh_copy(tmp, "no_trajectory")
    os.remove(os.path.join(folder, "slv_only", "trajectory.csv"))
    rc, out, err = run(folder)
    png = os.path.join(folder, "figures", "trajectory_topdown.png")
    check(rc == 0 and png in out.split(), "one method without trajectory.csv: the top-down figure is still drawn")
    check("slv_only: no trajectory.csv data" in err, "one method without trajectory.csv: named (%s)" % err.strip())
    check_png(png)


def case_label_and_log(tmp):
    """A method's summary.json `label` is its display name (titles and legends); --log draws every figure too."""
    import json

    folder = fresh_copy(tmp, "label")
    path = os.path.join(folder, "summary.json")
    summary = json.load(open(path))
    summary["methods"]["kf"]["label"] = "Fixed-R Kalman filter"
    json.dump(summary, open(path, "w"))
    rc, out, err = run(folder)
    check(rc == 0, "label: exit 0 (got %d; %s)" % (rc, err.strip()[-300:]))
    for png in ("nees_kf.png", "innovations_kf.png", "noise_kf.png"):
        title = png_text(os.path.join(folder, "figures", png)).get("Title", "")
        check("Fixed-R Kalman filter" in title and "kf " not in title,
              "label: %s's title uses the display name (%r)" % (png, title))
    title = png_text(os.path.join(folder, "figures", "nees_beta_matrix.png")).get("Title", "")
    check("beta_matrix" in title, "label: a method without a label keeps its name (%r)" % title)

    rc, out, err = run(folder, "--log", "--out", os.path.join(tmp, "log_figs"))
    check(rc == 0, "--log: exit 0 (got %d; %s)" % (rc, err.strip()[-300:]))
    linear = sorted(os.listdir(os.path.join(folder, "figures")))
    logged = sorted(os.listdir(os.path.join(tmp, "log_figs")))
    check(logged == linear, "--log: the same figures as the default (%s)" % logged)
    for p in logged:
        check_png(os.path.join(tmp, "log_figs", p))
    differ = [p for p in ("fig6_single_systems.png", "fig7_filters.png", "nees_kf.png")
              if open(os.path.join(tmp, "log_figs", p), "rb").read()
              != open(os.path.join(folder, "figures", p), "rb").read()]
    check(len(differ) == 3, "--log: the error and NEES figures differ from the linear default (%s)" % differ)


def case_scales(tmp):
    """Axis choice: linear by default whatever the spread; --log's auto switches to symlog only on a spread."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(SCRIPT)))
    import matplotlib.pyplot as plt
    import slvnav_plot as sp

    spread = [np.array([-1.0, 1.0, 0.5]), np.array([300.0, -500.0, 100.0])]
    close = [np.array([-1.0, 1.0, 0.5]), np.array([2.0, -3.0, 1.0])]
    for series, mode, want in ((spread, "linear", "linear"), (spread, "auto", "symlog"), (close, "auto", "linear"),
                               (close, "log", "symlog")):
        fig, ax = plt.subplots()
        sp.set_signed_scale(ax, series, mode)
        check(ax.get_yscale() == want, "set_signed_scale %s on %s: %s (got %s)"
              % (mode, "spread" if series is spread else "close", want, ax.get_yscale()))
        plt.close(fig)
    frame = sp.topdown_frame(np.array([0.0, 12.0, 12.0, 0.0]), np.array([0.0, 0.0, 6.0, 6.0]))
    check(frame is not None and np.allclose(frame, (-1.2, 13.2, -1.2, 7.2)),
          "top-down frame: reference extent + a tenth of its larger side (%s)" % (frame,))
    check(not sp.leaves_frame([0.0, 13.0, np.nan], [7.0, -1.0, 1e9], frame), "a path inside the frame stays")
    check(sp.leaves_frame([0.0, 13.5], [0.0, 0.0], frame), "a path beyond the frame leaves it")
    still = sp.topdown_frame(np.zeros(3), np.zeros(3))
    check(still == (-1.0, 1.0, -1.0, 1.0), "top-down frame of a reference that does not move: +-1 m (%s)" % (still,))
    m = sp.Method("x", {"label": "  "}, tmp)
    check(m.label == "x", "a blank label falls back to the name")


def case_units(tmp):
    """The helpers against independent values: chi-square(3) quantiles from the standard tables, and the nominal
    noise read from the fixed-R KF equal to the paper's R (0.3, 1.5, 1.5 deg as half-angles; 3, 3, 7 mm)."""
    sys.path.insert(0, os.path.dirname(os.path.abspath(SCRIPT)))
    import slvnav_plot as sp

    lo, hi = sp.chi2_3_quantile(0.025), sp.chi2_3_quantile(0.975)
    check(abs(lo - 0.2158) < 5e-4 and abs(hi - 9.3484) < 5e-4, "chi2(3) 95 %% interval [%.4f, %.4f]" % (lo, hi))
    check(abs(sp.chi2_3_quantile(0.5) - 2.3660) < 5e-4, "chi2(3) median")
    summary = sp.load_summary(FIXTURE)
    by_name = {n: sp.Method(n, summary["methods"][n], FIXTURE) for n in summary["methods"]}
    m = by_name["beta_matrix"]
    blocks = sp.update_blocks(m)
    nom, label = sp.nominal_noise(m, 0, sp.block_dim(m.updates, blocks[0]), by_name)
    half = np.deg2rad([0.3, 1.5, 1.5]) / 2.0
    paper_r = np.concatenate([half, [0.003, 0.003, 0.007]])
    check(nom is not None and np.allclose(nom, paper_r, rtol=1e-6), "nominal noise of beta_matrix = paper R (%s)"
          % nom)
    check("summary.json" in label, "nominal noise from summary.json's nominal_noise when present (%s)" % label)
    # Without nominal_noise rows (an older summary.json) the fixed U of the KF in the folder is the nominal.
    for entry in m.info.get("aiding") or []:
        entry.pop("nominal_noise", None)
    nom, label = sp.nominal_noise(m, 0, sp.block_dim(m.updates, blocks[0]), by_name)
    check(nom is not None and np.allclose(nom, paper_r, rtol=1e-6), "nominal noise from the KF = paper R (%s)" % nom)
    check("kf" in label, "nominal noise label names the KF it came from (%s)" % label)
    n_formed, n_acc, rej, notf = sp.reason_counts(m.updates, blocks[0])
    reasons = m.updates["reason"]
    formed = m.updates["formed"] == 1
    check(n_formed == int(formed.sum()) and sum(rej.values()) == int((formed & (m.updates["accepted"] == 0)).sum())
          and sum(notf.values()) == len(reasons) - n_formed, "reason counts add up (%s, %s)" % (rej, notf))


def main():
    with tempfile.TemporaryDirectory(prefix="slvnav_figures_") as tmp:
        for case in (case_full, case_trajectory_metrics, case_not_slvnav, case_damaged, case_selection,
                     case_topdown_missing, case_label_and_log, case_scales, case_units):
            try:
                case(tmp)
            except Exception as exc:  # a crash in one case is a failure of that case, the others still run
                import traceback

                traceback.print_exc()
                check(False, "%s raised %r" % (case.__name__, exc))
    print("%d passed, %d failed" % (len(PASSED), len(FAILED)))
    return 1 if FAILED else 0


if __name__ == "__main__":
    sys.exit(main())
