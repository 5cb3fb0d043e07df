#!/usr/bin/env python3
"""RMSE of every method after a start time, median over several `slvnav compare` output folders.

    /usr/bin/python3 rmse_window.py FOLDER [FOLDER ...] [--from S] [--methods a,b,...]

Reads <FOLDER>/summary.json (for the method names) and <FOLDER>/<method>/errors.csv (written by engine/src/output.cpp:
t_s, roll_deg, pitch_deg, heading_deg, east_m, north_m, height_m, nees_attitude, nees_position) and prints, per
method, the RMSE of each channel over the rows with t_s >= S, and the mean NEES of attitude and position over the
whole flight (as `slvnav compare` reports it), each the median over the folders. The engine's own table scores the
whole flight; this is for results that leave out an initial transient (README "The real flight": the first 5 s).

Needs numpy only. Exit status 0; 2 when a folder is not a slvnav output folder or a method is missing from one.
"""

import argparse
import json
import os
import sys

import numpy as np

CHANNELS = ["roll_deg", "pitch_deg", "heading_deg", "east_m", "north_m", "height_m"]


def fail(message):
    print(f"rmse_window.py: {message}", file=sys.stderr)
    sys.exit(2)


def method_names(folder):
    path = os.path.join(folder, "summary.json")
    try:
        with open(path, encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"not a slvnav output folder: {path}: {e}")
    methods = summary.get("methods")
    if not isinstance(methods, dict):
        fail(f"not a slvnav output folder: {path} has no \"methods\"")
    return list(methods)


def scores(folder, method, start):
    path = os.path.join(folder, method, "errors.csv")
    try:
        table = np.genfromtxt(path, delimiter=",", names=True)
    except OSError as e:
        fail(f"{path}: {e}")
    later = table[table["t_s"] >= start]
    if later.size == 0:
        fail(f"{path}: no row at or after {start} s")
    rmse = [float(np.sqrt(np.mean(later[c] ** 2))) for c in CHANNELS]
    nees = []
    for c in ("nees_attitude", "nees_position"):
        values = table[c][np.isfinite(table[c])] if c in table.dtype.names else []
        nees.append(float(np.mean(values)) if len(values) else float("nan"))
    return rmse + nees


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+")
    parser.add_argument("--from", dest="start", type=float, default=0.0, help="start of the RMSE window, s")
    parser.add_argument("--methods", default="", help="comma-separated methods (default: those of the first folder)")
    args = parser.parse_args()
    methods = args.methods.split(",") if args.methods else method_names(args.folders[0])
    for folder in args.folders[1:]:
        missing = set(methods) - set(method_names(folder))
        if missing:
            fail(f"{folder} lacks method(s) {', '.join(sorted(missing))}")
    width = max(len(m) for m in methods)
    header = ["roll/deg", "pitch/deg", "head/deg", "east/m", "north/m", "height/m", "NEES att", "NEES pos"]
    print(f"RMSE from {args.start:g} s, median of {len(args.folders)} run(s); NEES: mean over the flight")
    print(" ".join([" " * width] + [f"{h:>10}" for h in header]))
    for m in methods:
        medians = np.median(np.array([scores(f, m, args.start) for f in args.folders]), axis=0)
        print(" ".join([f"{m:<{width}}"] + [f"{v:10.4g}" for v in medians]))


if __name__ == "__main__":
    main()
