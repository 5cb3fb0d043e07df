#!/usr/bin/python3
"""Runs commands side by side: each of them in turn, N rounds; prints each one's median wall time and CPU time.

    engine/scripts/time_runs.py N "COMMAND 1" ["COMMAND 2" ...]

CPU is user + system time of the process and of the processes it waited for (wait4), in microseconds, not the
10 ms steps of /usr/bin/time. With two commands it also prints the ratio of their median wall times (README, "Two
cores"). A command that fails stops the measurement.
"""
import os, statistics, subprocess, sys, time
n = int(sys.argv[1]); cmds = [c.split() for c in sys.argv[2:]]
res = {i: ([], []) for i in range(len(cmds))}
for _ in range(n):
    for i, c in enumerate(cmds):
        t0 = time.perf_counter()
        p = subprocess.Popen(c, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t0
        if status != 0:
            sys.exit(f"time_runs.py: {' '.join(c)}: exit status {os.waitstatus_to_exitcode(status)}")
        res[i][0].append(wall); res[i][1].append(ru.ru_utime + ru.ru_stime)
for i, c in enumerate(cmds):
    w, cpu = res[i]
    print(f"{statistics.median(w)*1000:7.1f} ms wall  {statistics.median(cpu)*1000:7.1f} ms CPU  (wall min {min(w)*1000:.1f}, max {max(w)*1000:.1f})  {' '.join(c)}")
if len(cmds) == 2:
    print(f"wall ratio of medians: {statistics.median(res[0][0]) / statistics.median(res[1][0]):.2f}")
