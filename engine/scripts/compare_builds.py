#!/usr/bin/python3
"""Times the same slvnav command in two or more builds side by side, each build over several fresh copies of its files.

    engine/scripts/compare_builds.py [--copies K] [--rounds N] BUILD_DIR... -- SLVNAV_ARGS...

    engine/scripts/compare_builds.py /tmp/old/build build -- compare config/paper/compare.yaml --quiet --threads 1 \\
        --no-supervisor

Why copies: on this project's machines one build runs up to 5 % faster or slower from one copy of its files to
another (where the pages of its code lie in memory; README "CPU of the five-method job"), so a figure from one build
folder against one from another can be off by that much. Each BUILD_DIR's bin/slvnav and plugins/*.so are copied K
times (default 3) into a temporary folder, each copy with its own plugin index; the copies of all builds then run in
turn, N rounds (default 15), each with its own --out folder (appended to SLVNAV_ARGS). Prints, per build, the median
wall and CPU time over all its runs (CPU is user + system of the process and the processes it waited for, from
wait4) and each copy's median CPU, then each build's CPU against the first's. A run that fails stops the measurement.
"""
import os, shutil, statistics, subprocess, sys, tempfile, time


def main(argv):
    copies, rounds, builds = 3, 15, []
    if "--" not in argv:
        sys.exit(__doc__)
    args = argv[argv.index("--") + 1:]
    opts = argv[:argv.index("--")]
    i = 0
    while i < len(opts):
        if opts[i] in ("--copies", "--rounds") and i + 1 < len(opts):
            value = int(opts[i + 1])
            if value < 1:
                sys.exit(f"compare_builds.py: {opts[i]} must be at least 1")
            copies, rounds = (value, rounds) if opts[i] == "--copies" else (copies, value)
            i += 2
        else:
            builds.append(opts[i])
            i += 1
    if not builds or not args:
        sys.exit(__doc__)
    for b in builds:
        if not os.path.isfile(os.path.join(b, "bin", "slvnav")):
            sys.exit(f"compare_builds.py: {b}: no bin/slvnav (give a CMake build folder)")
    work = tempfile.mkdtemp(prefix="slvnav-compare-builds-")
    try:
        runs = []  # (build index, copy index, program)
        for bi, b in enumerate(builds):
            for k in range(copies):
                d = os.path.join(work, f"b{bi}c{k}")
                os.makedirs(os.path.join(d, "bin"))
                os.makedirs(os.path.join(d, "plugins"))
                shutil.copy2(os.path.join(b, "bin", "slvnav"), os.path.join(d, "bin"))
                plugins = os.path.join(b, "plugins")
                for f in sorted(os.listdir(plugins)):
                    if f.endswith(".so"):
                        shutil.copy2(os.path.join(plugins, f), os.path.join(d, "plugins"))
                program = os.path.join(d, "bin", "slvnav")
                subprocess.run([program, "plugins", "--write-index", os.path.join(d, "plugins"), "--quiet"],
                               check=True, stdout=subprocess.DEVNULL)
                runs.append((bi, k, program))
        wall = {r: [] for r in range(len(runs))}
        cpu = {r: [] for r in range(len(runs))}
        for _ in range(rounds):
            for r, (bi, k, program) in enumerate(runs):
                cmd = [program] + args + ["--out", os.path.join(work, f"out{r}")]
                start = time.perf_counter()
                p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
                _, status, usage = os.wait4(p.pid, 0)
                if status != 0:
                    sys.exit(f"compare_builds.py: {' '.join(cmd)}: exit status {os.waitstatus_to_exitcode(status)}")
                wall[r].append(time.perf_counter() - start)
                cpu[r].append(usage.ru_utime + usage.ru_stime)
        medians = []
        for bi, b in enumerate(builds):
            rs = [r for r, run in enumerate(runs) if run[0] == bi]
            all_wall = [w for r in rs for w in wall[r]]
            all_cpu = [c for r in rs for c in cpu[r]]
            medians.append(statistics.median(all_cpu))
            per_copy = ", ".join(f"{statistics.median(cpu[r]) * 1000:.1f}" for r in rs)
            print(f"{statistics.median(all_wall) * 1000:8.1f} ms wall {medians[-1] * 1000:8.1f} ms CPU"
                  f"  (copies' CPU medians: {per_copy})  {b}")
        for bi in range(1, len(builds)):
            print(f"CPU of {builds[bi]} against {builds[0]}: {medians[bi] / medians[0]:.3f}")
    finally:
        shutil.rmtree(work, ignore_errors=True)


if __name__ == "__main__":
    main(sys.argv[1:])
