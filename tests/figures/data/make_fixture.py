#!/usr/bin/env python3
"""Makes tests/figures/data/paper_run/ from a full `slvnav compare config/paper/compare.yaml --out FULL` folder.

    /usr/bin/python3 make_fixture.py FULL tests/figures/data/paper_run

Keeps four methods (two without a filter, two with), every 100th row of errors.csv, and a few update epochs of
each kind (accepted, rejected, not formed), every 100th row of
reference.csv and of each method's trajectory.csv, so that the small fixture still exercises every branch of
slvnav_plot.py. summary.json keeps the full run's metrics (the figures read them, not recompute them); plugin
paths are dropped because they name the machine that ran it.
"""

import json
import os
import sys

METHODS = ["ins_only", "slv_only", "kf", "beta_matrix"]


def pick_updates(lines, per_kind=10):
    header, rows = lines[0], lines[1:]
    kinds = {"accepted": [], "rejected": [], "not_formed": []}
    for r in rows:
        f = r.split(",")
        kind = "not_formed" if f[2] == "0" else ("accepted" if f[3] == "1" else "rejected")
        kinds[kind].append(r)
    keep = []
    for k, rs in kinds.items():
        n = per_kind if k != "not_formed" else 4
        step = max(1, len(rs) // n)
        keep += rs[::step][:n]
    keep.sort(key=lambda r: float(r.split(",")[0]))
    return [header] + keep


def main():
    full, out = sys.argv[1], sys.argv[2]
    with open(os.path.join(full, "summary.json")) as f:
        summary = json.load(f)
    summary["methods"] = {m: summary["methods"][m] for m in METHODS}
    summary.pop("plugins", None)
    for m in summary["methods"].values():
        m["warnings_first"] = m.get("warnings_first", [])[:1]
    os.makedirs(out, exist_ok=True)
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
        f.write("\n")
    with open(os.path.join(full, "reference.csv")) as f:
        lines = f.read().splitlines()
    with open(os.path.join(out, "reference.csv"), "w") as f:
        f.write("\n".join([lines[0]] + lines[1::100]) + "\n")
    for m in METHODS:
        os.makedirs(os.path.join(out, m), exist_ok=True)
        with open(os.path.join(full, m, "errors.csv")) as f:
            lines = f.read().splitlines()
        with open(os.path.join(out, m, "errors.csv"), "w") as f:
            f.write("\n".join([lines[0]] + lines[1::100]) + "\n")
        # trajectory_topdown.png: every 100th pose of each method and of the reference (the shape stays).
        with open(os.path.join(full, m, "trajectory.csv")) as f:
            lines = f.read().splitlines()
        with open(os.path.join(out, m, "trajectory.csv"), "w") as f:
            f.write("\n".join([lines[0]] + lines[1::100]) + "\n")
        up = os.path.join(full, m, "updates.csv")
        if os.path.exists(up):
            with open(up) as f:
                lines = f.read().splitlines()
            with open(os.path.join(out, m, "updates.csv"), "w") as f:
                f.write("\n".join(pick_updates(lines)) + "\n")


if __name__ == "__main__":
    main()
