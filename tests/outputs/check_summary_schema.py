#!/usr/bin/env python3
"""Every summary.json the program writes validates against docs/summary.schema.json.

Runs `slvnav compare` on every shipped configuration (cropped to its first 20 s, through a file that includes it),
on variants that produce the optional blocks (bias: given with imu_noise: file; a rest segment), and
`slvnav evaluate` on a trajectory file; validates each summary with the jsonschema package (Debian's
python3-jsonschema, installed by .ci/packages.txt). Then checks that the schema refuses what it must: a mixed-unit
list where the nominal noise is, a missing schema_version, an unknown key.

usage: check_summary_schema.py SLVNAV_EXE SOURCE_DIR WORK_DIR
"""
import copy
import json
import os
import pathlib
import shutil
import subprocess
import sys

import jsonschema

exe, source, work = sys.argv[1], pathlib.Path(sys.argv[2]).resolve(), pathlib.Path(sys.argv[3]).resolve()
schema = json.loads((source / "docs" / "summary.schema.json").read_text())
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)
shutil.rmtree(work, ignore_errors=True)
work.mkdir(parents=True)

failures = []


def run(name, args):
    out = work / name
    p = subprocess.run([exe] + args + ["--out", str(out), "--quiet", "--threads", "2"], capture_output=True, text=True)
    if p.returncode != 0:
        failures.append("%s: slvnav %s exited %d:\n%s" % (name, " ".join(args), p.returncode, p.stderr[-2000:]))
        return None
    return json.loads((out / "summary.json").read_text())


def check(name, summary):
    errors = sorted(validator.iter_errors(summary), key=lambda e: list(e.absolute_path))
    for e in errors[:5]:
        failures.append("%s: summary.json at /%s: %s" % (name, "/".join(map(str, e.absolute_path)), e.message[:300]))
    return not errors


def cropped(config, extra="", name=None):
    f = work / ((name or config.stem) + "_20s.yaml")
    f.write_text("include: %s\nduration_s: 20\n%s" % (config, extra))
    return f


checked = []
# Hidden files are not shipped: test_readme_examples writes (and removes) .readme-example-*.yaml in config/ while
# this runs under ctest -j (the race test_effective_config.cpp also skips).
configs = sorted(p for p in (source / "config").rglob("*.yaml")
                 if p.parent.name != "V1_01_easy" and not p.name.startswith("."))
for config in configs:
    s = run(config.stem, ["compare", str(cropped(config))])
    if s is not None and check(config.stem, s):
        checked.append(config.stem)

# The optional blocks: biases given and a noise file (initial_state_given), a rest segment (initial_state_rest).
euroc = source / "config" / "euroc" / "v1_01_ins_only.yaml"
given = cropped(euroc, "methods:\n  ins_only:\n    initial_state: {bias: given, gyro_bias_rad_s: [0.077, -0.0215, "
                       "-0.0022], accel_bias_m_s2: [0.031, -0.066, -0.018], imu_noise: file, imu_noise_file: %s}\n"
                % (source / "config" / "euroc" / "V1_01_easy" / "imu0_sensor.yaml"), "given")
s = run("given", ["compare", str(given)])
if s is not None and check("given", s):
    if "initial_state_given" not in s["methods"]["ins_only"]:
        failures.append("given: no initial_state_given block")
    checked.append("given")
rest = cropped(euroc, "methods:\n  ins_only:\n    initial_state: {bias: rest, roll_pitch: rest, imu_noise: rest}\n",
               "rest")
s = run("rest", ["compare", str(rest)])
if s is not None and check("rest", s):
    if "initial_state_rest" not in s["methods"]["ins_only"]:
        failures.append("rest: no initial_state_rest block")
    checked.append("rest")

# slvnav evaluate on a recorded trajectory (tests/metrics/data) against the shipped ground truth.
s = run("evaluate", ["evaluate", str(source / "tests" / "metrics" / "data" / "v1_01_mocap_aided_2hz.tum"),
                     str(source / "config" / "euroc" / "V1_01_easy" / "groundtruth_vicon2gt.csv"),
                     "--reference-format", "vicon2gt", "--reference-sensor-to-body", "0,0,1,0,-1,0,1,0,0"])
if s is not None and check("evaluate", s):
    checked.append("evaluate")

# The schema is not vacuous: it refuses a mixed-unit list, a missing version and an unknown key.
paper = json.loads((work / "compare" / "summary.json").read_text()) if (work / "compare").exists() else None
if paper is None:
    failures.append("no summary of config/paper/compare.yaml to derive the refusals from")
else:
    mixed = copy.deepcopy(paper)
    m = next(m for m in mixed["methods"].values() if m.get("aiding"))
    m["aiding"][0]["nominal_noise_sigma"] = [0.005, 0.026, 0.026, 0.003, 0.003, 0.007]
    unversioned = copy.deepcopy(paper)
    del unversioned["schema_version"]
    unknown = copy.deepcopy(paper)
    unknown["methods"][next(iter(unknown["methods"]))]["rmse_deg_or_m"] = 1.0
    for what, bad in [("a mixed-unit nominal_noise_sigma list", mixed), ("no schema_version", unversioned),
                      ("an unknown method key", unknown)]:
        if validator.is_valid(bad):
            failures.append("the schema accepts %s" % what)

print("validated %d summaries: %s" % (len(checked), ", ".join(checked)))
if failures:
    print("\n".join(failures))
    sys.exit(1)
if len(checked) < len(configs) + 3:
    sys.exit("fewer summaries validated than runs made")
