#!/usr/bin/env python3
"""Figures of a `slvnav compare` output folder, in the shape of Wang et al. 2019, Figures 5-7.

    /usr/bin/python3 slvnav_plot.py OUTPUT_FOLDER [--methods a,b,...] [--out DIR] [--log | --scale linear|auto|log]

Reads OUTPUT_FOLDER/summary.json and, per method, <method>/errors.csv and <method>/updates.csv (the formats are
written by engine/src/output.cpp and described in engine/include/slvnav/engine/comparison.hpp), and writes PNGs into
OUTPUT_FOLDER/figures/ (or --out):

    fig6_single_systems.png   error time series of the methods without a filter (paper Figure 6 (a), (b))
    fig7_filters.png          error time series of the filtered methods (paper Figure 7 (a), (b))
    fig5_mean_rmse.png        mean error and RMSE per channel per method (paper Figure 5, for any set of methods),
                              with the paper's Table 1 RMSE (its real flight) as dashed lines
    trajectory_topdown.png    north over east of reference.csv and each <method>/trajectory.csv, clipped to the
                              reference's extent (the legend names the methods that leave it)
    noise_<method>.png        adapted measurement noise sigma (sqrt U_ii) per channel over time
    innovations_<method>.png  innovations with +-3 sigma bounds, accepted vs rejected epochs
    nees_<method>.png         NEES of attitude and position with the chi-square(3) 95 % interval
    trajectory_metrics.png    ATE RMSE per alignment and RPE mean per length, translation and rotation, per method
                              (summary.json's trajectory_metrics, trajectory_metrics.hpp)

Axes are linear by default (the engine's call passes only the folder); --log gives log/symlog axes where a panel's
values span decades. Titles are one line; the run (config file, seed, config hash, version) is in each PNG's text
metadata (Description). Legends use a method's summary.json "label" when it has one, else its name.

Called by `slvnav compare --figures` with /usr/bin/python3 (Debian's python3-matplotlib and python3-numpy); needs
nothing else. Exit status: 0 on success, 2 when the folder is not a slvnav output folder or an argument is wrong.
"""

import argparse
import json
import math
import os
import sys

try:
    import numpy as np
    import matplotlib

    matplotlib.use("Agg")  # never open a window: the engine runs this without a display
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from matplotlib.ticker import FixedFormatter, FixedLocator, NullLocator
except ImportError as exc:  # pragma: no cover - depends on the interpreter
    sys.stderr.write(
        "slvnav_plot: %s\nslvnav_plot: run it with Debian's python3 (/usr/bin/python3) and install "
        "python3-matplotlib and python3-numpy (apt-get install python3-matplotlib python3-numpy)\n" % exc
    )
    sys.exit(2)

# Error channels of errors.csv and summary.json, in the order of the paper's Table 1.
CHANNELS = [
    ("roll", "roll_deg", "Roll error", "deg"),
    ("pitch", "pitch_deg", "Pitch error", "deg"),
    ("heading", "heading_deg", "Heading error", "deg"),
    ("east", "east_m", "East error", "m"),
    ("north", "north_m", "North error", "m"),
    ("height", "height_m", "Height error", "m"),
]

# Measurement channels of the paper's relative pose model (relative_pose_paper, docs/math.md §5): the rotation part is
# the vector part of the relative quaternion (half-angle, rad), the translation part in metres.
PAPER_MEAS_CHANNELS = [
    ("rot x", "half-angle rad"),
    ("rot y", "half-angle rad"),
    ("rot z", "half-angle rad"),
    ("trans x", "m"),
    ("trans y", "m"),
    ("trans z", "m"),
]

# The paper's Table 1 RMSE (its real flight, its method), as README.md quotes it: deg for attitude, m for position.
# It is the only level the paper states for these channels, so it is the only one drawn (on the RMSE bars of
# fig5_mean_rmse.png); it is a real flight, not this simulation, and the legend says so.
PAPER_TABLE1_RMSE = {"roll": 0.2376, "pitch": 0.1857, "heading": 0.4794, "east": 0.431, "north": 0.342,
                     "height": 0.104}
PAPER_TABLE1_LABEL = "paper, Table 1 (real flight): RMSE"

DPI = 150
# A channel whose largest |value| exceeds the smallest method's typical size by this factor is drawn on a
# logarithmic (or, for signed errors, symmetric-logarithmic) axis.
DECADES_RATIO = 30.0
NAME_MAX = 36  # legend and title entries are shortened beyond this many characters
FILE_STEM_MAX = 120


class NotSlvnavFolder(Exception):
    pass


# ----------------------------------------------------------------------------------------------------------------
# Reading


def load_summary(folder):
    path = os.path.join(folder, "summary.json")
    if not os.path.isdir(folder):
        raise NotSlvnavFolder("'%s' is not a folder" % folder)
    if not os.path.isfile(path):
        raise NotSlvnavFolder("'%s' has no summary.json" % folder)
    try:
        with open(path, "r", encoding="utf-8") as f:
            summary = json.load(f)
    except (OSError, ValueError) as exc:
        raise NotSlvnavFolder("cannot read '%s': %s" % (path, exc))
    if not isinstance(summary, dict) or not isinstance(summary.get("methods"), dict):
        raise NotSlvnavFolder("'%s' has no \"methods\" object" % path)
    return summary


def read_csv(path, text_columns=()):
    """Reads a slvnav CSV into {column: array}. Numeric columns become float arrays (empty field = NaN); the
    columns named in text_columns stay lists of str. Returns None when the file is missing or has no header."""
    try:
        with open(path, "r", encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError:
        return None
    lines = [ln for ln in lines if ln.strip() and not ln.startswith("#")]
    if not lines:
        return None
    header = [h.strip() for h in lines[0].split(",")]
    rows = [ln.split(",") for ln in lines[1:]]
    ncol = len(header)
    # A truncated last line (a run killed while writing) is padded instead of failing the whole figure.
    rows = [r + [""] * (ncol - len(r)) if len(r) < ncol else r[:ncol] for r in rows]
    out = {}
    if not rows:
        for h in header:
            out[h] = [] if h in text_columns else np.empty(0)
        return out
    table = np.array(rows, dtype=object)
    for j, h in enumerate(header):
        col = table[:, j]
        if h in text_columns:
            out[h] = [str(v).strip() for v in col]
            continue
        col = np.char.strip(col.astype(str))
        col[col == ""] = "nan"
        try:
            out[h] = col.astype(float)
        except ValueError:
            vals = np.full(len(col), np.nan)
            for i, v in enumerate(col):
                try:
                    vals[i] = float(v)
                except ValueError:
                    pass
            out[h] = vals
    return out


def nrows(table):
    if not table:
        return 0
    first = next(iter(table.values()))
    return len(first)


class Method:
    def __init__(self, name, info, folder):
        self.name = name
        self.info = info if isinstance(info, dict) else {}
        # The display name of legends and titles: the YAML's optional per-method `label:` (summary.json carries it
        # only when set), else the method's name. File names keep the name, which is unique and stable.
        lab = self.info.get("label")
        self.label = lab.strip() if isinstance(lab, str) and lab.strip() else name
        self.filtered = "filter" in self.info
        self.errors = read_csv(os.path.join(folder, name, "errors.csv"))
        self.updates = read_csv(os.path.join(folder, name, "updates.csv"), text_columns=("reason", "model_state"))
        self.colour = None

    def has_errors(self):
        return nrows(self.errors) > 0 and "t_s" in self.errors

    def has_updates(self):
        return nrows(self.updates) > 0 and "t_s" in self.updates

    def metric(self, channel, what):
        m = self.info.get("metrics", {})
        v = m.get(channel, {}).get(what) if isinstance(m, dict) and isinstance(m.get(channel), dict) else None
        if v is None:
            return math.nan
        try:
            return float(v)
        except (TypeError, ValueError):
            return math.nan


# ----------------------------------------------------------------------------------------------------------------
# Helpers


def short(name, n=NAME_MAX):
    """Middle ellipsis, so two long names that differ only at the end stay distinguishable."""
    name = str(name)
    if len(name) <= n:
        return name
    keep = n - 1
    return name[: (keep + 1) // 2] + "\u2026" + name[len(name) - keep // 2:]


def file_stem(name):
    safe = "".join(c if (c.isalnum() or c in "-_.") else "_" for c in name)
    if len(safe) > FILE_STEM_MAX:
        import hashlib

        safe = safe[: FILE_STEM_MAX - 9] + "-" + hashlib.sha1(name.encode()).hexdigest()[:8]
    return safe


def run_label(summary):
    """The run's identification (config file, seed, config hash, slvnav version). It goes into every PNG's text
    metadata ("Description"), not into the drawing: the titles stay one line saying what the figure shows."""
    parts = [str(summary.get("config_file") or "?"), "seed %s" % summary.get("seed", "?")]
    if summary.get("config_hash"):
        parts.append("config %s" % summary["config_hash"])
    if summary.get("slvnav_version"):
        parts.append("slvnav %s" % summary["slvnav_version"])
    return ", ".join(parts)


def assign_colours(all_names):
    """One colour per method, from the method order in summary.json, so a method keeps its colour in every figure
    and whatever --methods selects."""
    # Red is kept out of the palette: it marks rejected measurements in the innovation figures.
    def reddish(c):
        return c[0] > 0.6 and c[1] < 0.35 and c[2] < 0.35

    base = list(plt.get_cmap("tab10").colors)
    extra = list(plt.get_cmap("Dark2").colors) + list(plt.get_cmap("tab20b").colors)
    palette = [c for c in base + [c for c in extra if c not in base] if not reddish(c)]
    return {n: palette[i % len(palette)] for i, n in enumerate(all_names)}


def finite(a):
    a = np.asarray(a, dtype=float)
    return a[np.isfinite(a)]


def typical_size(values):
    """RMS of the finite values (0 when none)."""
    v = finite(values)
    return float(np.sqrt(np.mean(v * v))) if v.size else 0.0


def set_signed_scale(ax, series, mode):
    """Linear axis, or symmetric-log when the methods' sizes span decades (the paper's Figure 6 has INS-only position
    in hundreds of metres next to SLV-only in metres). The linear region is the smallest method's RMS, so that
    method is still drawn linearly and keeps its sign."""
    sizes = [typical_size(s) for s in series]
    sizes = [s for s in sizes if s > 0]
    peak = max((float(np.max(np.abs(finite(s)))) for s in series if finite(s).size), default=0.0)
    if mode == "linear" or not sizes or peak <= 0:
        return False
    lin = min(sizes)
    if mode == "log" or peak / lin > DECADES_RATIO:
        ax.set_yscale("symlog", linthresh=lin, linscale=0.6)
        symlog_ticks(ax, lin, peak)
        ax.axhspan(-lin, lin, color="0.93", zorder=0, lw=0)
        return True
    return False


def tick_text(v):
    if v == 0:
        return "0"
    if 1e-3 <= abs(v) < 1e4:
        return "%g" % v
    mant, exp = ("%.0e" % v).split("e")
    return "%se%d" % (mant, int(exp))


def symlog_ticks(ax, lin, peak):
    """0 and +-10^k for the decades above the linear region: matplotlib's default symlog ticks overlap inside the
    linear region and cost most of the drawing time (minor ticks)."""
    k0 = int(math.ceil(math.log10(lin)))
    if 10.0 ** k0 < 2.0 * lin:  # a decade tick too close to the edge of the band crowds the 0 label
        k0 += 1
    k1 = int(math.ceil(math.log10(peak)))
    decades = [10.0 ** k for k in range(k0, max(k0, k1) + 1)]
    ticks = sorted([-d for d in decades] + [0.0] + decades)
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_major_formatter(FixedFormatter([tick_text(v) for v in ticks]))
    ax.yaxis.set_minor_locator(NullLocator())


def log_ticks(ax, lo, hi):
    """Decade ticks (plus 2 and 5 when less than two decades are shown), no minor ticks: see symlog_ticks."""
    lo, hi = max(lo, 1e-300), max(hi, lo * 1.0001)
    k0, k1 = int(math.floor(math.log10(lo))), int(math.ceil(math.log10(hi)))
    ticks = []
    for mult in ((1.0,), (1.0, 2.0, 5.0), tuple(float(m) for m in range(1, 10))):
        ticks = [m * 10.0 ** k for k in range(k0, k1 + 1) for m in mult if lo <= m * 10.0 ** k <= hi]
        if len(ticks) >= 3 or (len(mult) == 1 and len(ticks) >= 2 and k1 - k0 > 2):
            break
    if len(ticks) < 2:
        ticks = [lo, math.sqrt(lo * hi), hi]
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_major_formatter(FixedFormatter([tick_text(float("%.3g" % v)) for v in ticks]))
    ax.yaxis.set_minor_locator(NullLocator())


def save(fig, path, summary, written):
    # The PNG's Title is the drawn suptitle itself, so a check of the metadata is a check of what is drawn.
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    metadata = {"Title": title, "Description": run_label(summary),
                "Source": "slvnav %s, engine/scripts/slvnav_plot.py" % summary.get("slvnav_version", "?")}
    # zlib level 3 instead of 6: a third of the encoding time for files ~15 % larger.
    fig.savefig(path, dpi=DPI, metadata=metadata, pil_kwargs={"compress_level": 3})
    plt.close(fig)
    written.append(path)


def empty_axes_note(ax, text):
    ax.text(0.5, 0.5, text, ha="center", va="center", transform=ax.transAxes, color="0.4")
    ax.set_xticks([])
    ax.set_yticks([])


# ----------------------------------------------------------------------------------------------------------------
# Figures 6 and 7: error time series


def fig_time_series(methods, title, path, summary, mode, written):
    """Two panels side by side: (a) attitude (roll, pitch, heading), (b) position (east, north, height)."""
    fig, axes = plt.subplots(3, 2, figsize=(13, 8.2), sharex=True)
    with_data = [m for m in methods if m.has_errors()]
    without = [m for m in methods if not m.has_errors()]
    for k, (key, col, label, unit) in enumerate(CHANNELS):
        ax = axes[k % 3, k // 3]
        series = []
        for m in with_data:
            if col not in m.errors:
                continue
            t, e = m.errors["t_s"], m.errors[col]
            ax.plot(t, e, color=m.colour, lw=1.0, label=short(m.label))
            series.append(e)
        symlog = False
        if not series:
            empty_axes_note(ax, "no %s error data" % key)
        else:
            symlog = set_signed_scale(ax, series, mode)
        ax.axhline(0.0, color="0.5", lw=0.6, zorder=1)
        # The axis kind is said at the axis: the title is one line.
        ax.set_ylabel("%s (%s)%s" % (label, unit, ", symlog" if symlog else ""))
        ax.grid(True, which="major", alpha=0.35)
    axes[0, 0].set_title("(a) attitude error", fontsize=11)
    axes[0, 1].set_title("(b) position error", fontsize=11)
    for ax in axes[2]:
        ax.set_xlabel("time (s)")
    handles = [Line2D([], [], color=m.colour, lw=2, label=short(m.label)) for m in with_data]
    handles += [Line2D([], [], color=m.colour, lw=2, ls=":", label=short(m.label) + " (no errors.csv data)")
                for m in without]
    if any(ax.get_yscale() == "symlog" for ax in axes.flat):
        handles.append(plt.Rectangle((0, 0), 1, 1, color="0.93", label="symlog: linear inside the band"))
    fig.suptitle(title, fontsize=11)
    if handles:
        fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 5), frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.05 if handles else 0, 1, 1))
    save(fig, path, summary, written)


# ----------------------------------------------------------------------------------------------------------------
# Figure 5: mean error and RMSE


def fmt_value(v):
    if not math.isfinite(v):
        return "n/a"
    a = abs(v)
    if a >= 1000:
        return "%.0f" % v
    if a >= 10:
        return "%.1f" % v
    if a >= 0.1:
        return "%.2f" % v
    return "%.2g" % v


def fig_mean_rmse(methods, path, summary, mode, written):
    """Per channel: one group per method, the mean error (hatched) and the RMSE (solid) side by side, values
    printed on the bars. A channel spanning decades gets a log axis; there the mean is drawn as |mean| and its sign
    is in the printed value."""
    fig, axes = plt.subplots(2, 3, figsize=(13, 7.6))
    n = len(methods)
    width = 0.38
    x = np.arange(n)
    log_channels = []
    for k, (key, col, label, unit) in enumerate(CHANNELS):
        ax = axes[k // 3, k % 3]
        means = np.array([m.metric(key, "mean") for m in methods])
        rmses = np.array([m.metric(key, "rmse") for m in methods])
        vals = finite(np.concatenate([np.abs(means), rmses]))
        positive = vals[vals > 0]
        use_log = mode == "log" or (
            mode == "auto" and positive.size > 1 and positive.max() / positive.min() > DECADES_RATIO
        )
        if use_log:
            log_channels.append(key)
        mean_h = np.abs(means) if use_log else means
        cols = [m.colour for m in methods]
        b1 = ax.bar(x - width / 2, np.nan_to_num(mean_h), width, color=cols, alpha=0.45, hatch="///",
                    edgecolor=cols, lw=0.8)
        b2 = ax.bar(x + width / 2, np.nan_to_num(rmses), width, color=cols, edgecolor="k", lw=0.5)
        fs = 7 if n <= 6 else 6
        ax.bar_label(b1, labels=[fmt_value(v) for v in means], fontsize=fs, rotation=90, padding=2)
        ax.bar_label(b2, labels=[fmt_value(v) for v in rmses], fontsize=fs, rotation=90, padding=2)
        paper = PAPER_TABLE1_RMSE.get(key)
        if paper is not None:
            ax.axhline(paper, color="k", ls="--", lw=1.0, zorder=4)
            positive = np.append(positive, paper)  # the level stays inside the axis
        if use_log and positive.size:
            ax.set_yscale("log")
            ax.set_ylim(positive.min() / 3, positive.max() * 30)
            log_ticks(ax, positive.min() / 3, positive.max() * 30)
        else:
            lo = min(0.0, float(np.nanmin(mean_h)) if np.isfinite(mean_h).any() else 0.0)
            hi = max(float(vals.max()) if vals.size else 1.0, paper or 0.0, 1e-12)
            ax.set_ylim(lo * 1.45 if lo < 0 else 0, hi * 1.45)
            ax.axhline(0, color="0.4", lw=0.6)
        ax.set_title(label.replace(" error", ""), fontsize=11)
        ax.set_ylabel("%s (%s)%s" % ("|mean|, RMSE" if use_log else "mean, RMSE", unit, ", log" if use_log else ""))
        ax.set_xticks(x)
        ax.set_xticklabels([short(m.label, 14) for m in methods], rotation=30, ha="right", fontsize=8)
        ax.grid(True, axis="y", which="major", alpha=0.35)
    handles = [plt.Rectangle((0, 0), 1, 1, color=m.colour, label=short(m.label)) for m in methods]
    handles += [plt.Rectangle((0, 0), 1, 1, facecolor="0.8", edgecolor="0.3", hatch="///", label="mean error"),
                plt.Rectangle((0, 0), 1, 1, facecolor="0.5", edgecolor="k", label="RMSE"),
                Line2D([], [], color="k", ls="--", lw=1.0, label=PAPER_TABLE1_LABEL)]
    if log_channels:
        handles.append(Line2D([], [], color="none", label="log axis: bar height |mean|, printed value signed"))
    fig.suptitle("Mean error and RMSE per channel (cf. Wang et al. 2019, Figure 5)", fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 7), frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save(fig, path, summary, written)


# ----------------------------------------------------------------------------------------------------------------
# Top-down trajectory


def topdown_frame(east, north):
    """The reference's east/north extent plus a margin of a tenth of its larger side (1 m when the reference does
    not move), so that a method that diverges by kilometres does not shrink the reference to a dot."""
    e, n = finite(east), finite(north)
    if not e.size or not n.size:
        return None
    span = max(float(e.max() - e.min()), float(n.max() - n.min()))
    margin = 0.1 * span if span > 0 else 1.0
    return (float(e.min()) - margin, float(e.max()) + margin, float(n.min()) - margin, float(n.max()) + margin)


def leaves_frame(east, north, frame):
    e, n = np.asarray(east, dtype=float), np.asarray(north, dtype=float)
    ok = np.isfinite(e) & np.isfinite(n)
    x0, x1, y0, y1 = frame
    return bool(np.any(ok & ((e < x0) | (e > x1) | (n < y0) | (n > y1))))


def fig_topdown(reference, methods, path, summary, written):
    """North over east of the reference and of each method (trajectory.csv), equal aspect, axes clipped to the
    reference's extent: a method leaving that frame is marked so in the legend."""
    frame = topdown_frame(reference["east_m"], reference["north_m"])
    # The figure takes the frame's shape (equal aspect), between 1:2 and 2:1, plus room for title and legend.
    ratio = min(2.0, max(0.5, (frame[3] - frame[2]) / (frame[1] - frame[0])))
    fig, ax = plt.subplots(figsize=(10.0, 10.0 * ratio + 2.0))
    ax.plot(reference["east_m"], reference["north_m"], color="k", lw=1.6, label="reference", zorder=3)
    ok = np.isfinite(reference["east_m"]) & np.isfinite(reference["north_m"])
    i0 = int(np.argmax(ok))
    ax.plot(reference["east_m"][i0], reference["north_m"][i0], marker="*", ms=14, color="k", ls="none",
            label="start", zorder=5)
    for m, traj in methods:
        label = short(m.label)
        if leaves_frame(traj["east_m"], traj["north_m"], frame):
            label += " (leaves the frame)"
        ax.plot(traj["east_m"], traj["north_m"], color=m.colour, lw=1.0, label=label, zorder=4)
    ax.set_xlim(frame[0], frame[1])
    ax.set_ylim(frame[2], frame[3])
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.grid(True, alpha=0.35)
    fig.suptitle("Top-down trajectory: north over east", fontsize=11)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=2, frameon=False, fontsize=9)
    fig.tight_layout()
    save(fig, path, summary, written)


# ----------------------------------------------------------------------------------------------------------------
# ATE and RPE


def trajectory_metrics(m):
    """The method's summary.json trajectory_metrics when it was computed and not refused as a whole, else None."""
    tm = m.info.get("trajectory_metrics")
    if not isinstance(tm, dict) or "refused" in tm or not isinstance(tm.get("ate"), dict):
        return None
    return tm


def stat(block, key, what):
    """block[key][what] as a float, NaN when absent (a refused part, or no RPE pair at that length)."""
    v = block.get(key, {}).get(what) if isinstance(block, dict) and isinstance(block.get(key), dict) else None
    try:
        return float(v)
    except (TypeError, ValueError):
        return math.nan


def log_if_spread(ax, values, mode):
    """A log axis when the positive values span more than DECADES_RATIO (a diverged method beside a good one)."""
    v = finite(np.asarray(values, dtype=float))
    v = v[v > 0]
    if mode == "log" or (mode == "auto" and v.size > 1 and v.max() / v.min() > DECADES_RATIO):
        ax.set_yscale("log")
        return True
    return False


def fig_trajectory_metrics(methods, path, summary, mode, written):
    """Top: ATE RMSE per alignment (translation, rotation), one bar per method, a refused alignment left empty;
    bottom: RPE mean per sub-trajectory length (translation in % of the length, rotation), one line per method."""
    alignments = (summary.get("trajectory_metrics_options") or {}).get("alignment") or []
    fig, axes = plt.subplots(2, 2, figsize=(13, 8.4))
    n = len(methods)
    width = 0.8 / max(n, 1)
    x = np.arange(len(alignments))
    for col, (key, unit) in enumerate((("translation_m", "m"), ("rotation_deg", "deg"))):
        ax = axes[0, col]
        values = []
        for i, m in enumerate(methods):
            ate = trajectory_metrics(m)["ate"]
            v = np.array([stat(ate.get(a, {}), key, "rmse") for a in alignments])
            values.extend(v)
            bars = ax.bar(x - 0.4 + (i + 0.5) * width, np.nan_to_num(v), width, color=m.colour, edgecolor="k", lw=0.4)
            ax.bar_label(bars, labels=[fmt_value(t) for t in v], fontsize=6 if n > 4 else 7, rotation=90, padding=2)
        use_log = log_if_spread(ax, values, mode)
        ax.set_xticks(x)
        ax.set_xticklabels(alignments)
        ax.set_xlabel("alignment")
        ax.set_ylabel("ATE RMSE (%s)%s" % (unit, ", log" if use_log else ""))
        ax.set_title("ATE, %s" % ("translation" if col == 0 else "rotation"))
        ax.grid(True, axis="y", alpha=0.35)
    for col, (key, unit) in enumerate((("translation_percent", "% of length"), ("rotation_deg", "deg"))):
        ax = axes[1, col]
        values = []
        for m in methods:
            rows = trajectory_metrics(m).get("rpe", {}).get("lengths") or []
            d = np.array([float(r.get("length_m", math.nan)) for r in rows])
            v = np.array([stat(r, key, "mean") for r in rows])
            values.extend(v)
            if d.size:
                ax.plot(d, v, "o-", color=m.colour, lw=1.2, ms=4)
        use_log = log_if_spread(ax, values, mode)
        ax.set_xlabel("sub-trajectory length (m of the reference's path)")
        ax.set_ylabel("RPE mean (%s)%s" % (unit, ", log" if use_log else ""))
        ax.set_title("RPE, %s" % ("translation" if col == 0 else "rotation"))
        ax.grid(True, alpha=0.35)
    handles = [plt.Rectangle((0, 0), 1, 1, color=m.colour, label=short(m.label)) for m in methods]
    fig.suptitle("Absolute and relative trajectory error", fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=min(len(handles), 7), frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save(fig, path, summary, written)


# ----------------------------------------------------------------------------------------------------------------
# Per filtered method: noise, innovations, NEES


def meas_channel_label(i, dim):
    if dim == len(PAPER_MEAS_CHANNELS):
        name, unit = PAPER_MEAS_CHANNELS[i]
        return "ch %d: %s" % (i, name), unit
    return "ch %d" % i, "model units"


def update_blocks(m):
    """Splits updates.csv by aiding index: {aiding: row mask}."""
    u = m.updates
    aiding = u.get("aiding", np.zeros(nrows(u)))
    aiding = np.where(np.isfinite(aiding), aiding, -1).astype(int)
    return {a: aiding == a for a in sorted(set(aiding.tolist())) if a >= 0}


def block_dim(u, mask):
    dims = finite(u.get("dim", np.empty(0))[mask])
    return int(dims.max()) if dims.size else 0


def nominal_noise(m, aiding, dim, by_name):
    """The nominal measurement noise sigma (sqrt of U0 = r_scale R) to mark on the noise figure.

    In order of preference: the aiding entry's "nominal_noise" rows in summary.json (the last formed measurement's
    sqrt(diag R), each row with its unit), else the fixed U of a method in the same folder whose filter is
    kalman_filter (U = U0 on every epoch) with an aiding of the same dimension. Returns (sigmas or None, label)."""
    entries = m.info.get("aiding") or []
    rows = entries[aiding].get("nominal_noise") if aiding < len(entries) else None
    if isinstance(rows, list) and len(rows) >= dim:
        return np.array([r["sigma"] for r in rows[:dim]], dtype=float), "nominal sigma (summary.json)"
    for other in by_name.values():
        if other.info.get("filter") != "kalman_filter" or not other.has_updates():
            continue
        u = other.updates
        blocks = update_blocks(other)
        mask = blocks.get(aiding)
        if mask is None or block_dim(u, mask) != dim:
            continue
        sig = []
        for i in range(dim):
            v = finite(u.get("noise_sigma_%d" % i, np.empty(0))[mask])
            sig.append(float(np.median(v)) if v.size else math.nan)
        label = "nominal sigma (fixed U of %s)" % short(other.label, 20)
        return np.array(sig), label
    return None, ""


def reason_counts(u, mask):
    formed = u.get("formed", np.zeros(nrows(u)))[mask] == 1
    accepted = u.get("accepted", np.zeros(nrows(u)))[mask] == 1
    reasons = np.array(u.get("reason", [""] * nrows(u)), dtype=object)[mask]
    rejected, not_formed = {}, {}
    for f, a, r in zip(formed, accepted, reasons):
        r = r or "unknown"
        if f and not a:
            rejected[r] = rejected.get(r, 0) + 1
        elif not f:
            not_formed[r] = not_formed.get(r, 0) + 1
    return int(formed.sum()), int((formed & accepted).sum()), rejected, not_formed


def counts_text(n_formed, n_acc, rejected, not_formed):
    parts = ["accepted %d of %d formed" % (n_acc, n_formed)]
    if rejected:
        parts.append("rejected: " + ", ".join("%s %d" % kv for kv in sorted(rejected.items())))
    if not_formed:
        parts.append("not formed: " + ", ".join("%s %d" % kv for kv in sorted(not_formed.items())))
    return "; ".join(parts)


def grid_for(dim):
    cols = 3 if dim > 2 else max(dim, 1)
    rows = int(math.ceil(max(dim, 1) / cols))
    return rows, cols


def fig_noise(m, aiding, mask, suffix, path, summary, by_name, mode, written):
    u = m.updates
    dim = block_dim(u, mask)
    formed = mask & (u.get("formed", np.zeros(nrows(u))) == 1)
    rows, cols = grid_for(dim)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.3 * rows + 1.2), squeeze=False, sharex=True)
    nom, nom_label = nominal_noise(m, aiding, dim, by_name)
    t = u["t_s"][formed]
    for i in range(rows * cols):
        ax = axes[i // cols, i % cols]
        if i >= dim:
            ax.set_visible(False)
            continue
        s = u.get("noise_sigma_%d" % i, np.full(nrows(u), np.nan))[formed]
        name, unit = meas_channel_label(i, dim)
        ok = np.isfinite(s) & (s > 0)
        has_nom = nom is not None and i < len(nom) and np.isfinite(nom[i]) and nom[i] > 0
        if has_nom:
            ax.axhline(nom[i], color="k", ls="--", lw=1.0, label=nom_label)
        if ok.any():
            ax.plot(t[ok], s[ok], color=m.colour, lw=1.0, label="adapted sigma = sqrt(U_ii)")
            lo, hi = float(s[ok].min()), float(s[ok].max())
            if has_nom:
                lo, hi = min(lo, nom[i]), max(hi, nom[i])
            if mode == "linear":
                ax.set_ylim(0.0, hi * 1.15)  # a sigma is >= 0: the zero line shows how far U moved from U0
            else:
                ax.set_yscale("log")
                lo, hi = lo / 1.6, hi * 1.6
                ax.set_ylim(lo, hi)
                log_ticks(ax, lo, hi)
        else:
            empty_axes_note(ax, "no positive noise sigma")
        ax.set_title(name, fontsize=10)
        ax.set_ylabel("noise sigma (%s)%s" % (unit, "" if mode == "linear" else ", log"))
        ax.grid(True, which="major", alpha=0.3)
        if i // cols == rows - 1 or i + cols >= dim:
            ax.set_xlabel("time (s)")
    handles = [Line2D([], [], color=m.colour, lw=1.5, label="adapted sigma = sqrt(U_ii) at each formed epoch")]
    if nom is not None:
        handles.append(Line2D([], [], color="k", ls="--", lw=1.0, label=nom_label))
    else:
        handles.append(Line2D([], [], color="none", label="nominal sigma unknown (no kalman_filter method here)"))
    fig.suptitle("Measurement noise U used by %s%s (filter %s)" % (short(m.label), suffix, m.info.get("filter", "?")),
                 fontsize=11)
    fig.legend(handles=handles, loc="lower center", ncol=2, frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.06, 1, 1))
    save(fig, path, summary, written)


def fig_innovations(m, aiding, mask, suffix, path, summary, mode, written):
    u = m.updates
    dim = block_dim(u, mask)
    formed = mask & (u.get("formed", np.zeros(nrows(u))) == 1)
    accepted = formed & (u.get("accepted", np.zeros(nrows(u))) == 1)
    rejected = formed & ~accepted
    n_formed, n_acc, rej, notf = reason_counts(u, mask)
    rows, cols = grid_for(dim)
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.3 * rows + 1.3), squeeze=False, sharex=True)
    t_all = u["t_s"]
    sym = []
    for i in range(rows * cols):
        ax = axes[i // cols, i % cols]
        if i >= dim:
            ax.set_visible(False)
            continue
        inn = u.get("innovation_%d" % i, np.full(nrows(u), np.nan))
        sig = u.get("innovation_sigma_%d" % i, np.full(nrows(u), np.nan))
        name, unit = meas_channel_label(i, dim)
        order = np.argsort(t_all[formed], kind="stable")
        tf, sf = t_all[formed][order], 3.0 * sig[formed][order]
        ax.fill_between(tf, -sf, sf, color="0.85", lw=0, step="mid", zorder=0)
        ax.plot(tf, sf, color="0.35", lw=0.7, drawstyle="steps-mid")
        ax.plot(tf, -sf, color="0.35", lw=0.7, drawstyle="steps-mid")
        ax.plot(t_all[accepted], inn[accepted], "o", ms=2.6, mew=0, color=m.colour, zorder=3)
        ax.plot(t_all[rejected], inn[rejected], "x", ms=3.0, mew=0.7, color="red", zorder=2)
        # Innovations of a diverged filter reach 100x their sigma: a symmetric-log axis keeps the 3 sigma band
        # (linear) and the outliers (logarithmic) in one view.
        band = finite(sf)
        peak = finite(np.abs(inn[formed]))
        if (mode != "linear" and band.size and peak.size and np.median(band) > 0
                and (mode == "log" or peak.max() / np.median(band) > DECADES_RATIO)):
            ax.set_yscale("symlog", linthresh=float(np.median(band)), linscale=1.0)
            symlog_ticks(ax, float(np.median(band)), float(peak.max()))
            sym.append(str(i))
        ax.axhline(0, color="0.5", lw=0.5)
        ax.set_title(name, fontsize=10)
        ax.set_ylabel("innovation (%s)" % unit)
        ax.grid(True, alpha=0.3)
        if i // cols == rows - 1 or i + cols >= dim:
            ax.set_xlabel("time (s)")
        if not formed.any():
            empty_axes_note(ax, "no formed measurement")
    handles = [
        Line2D([], [], marker=".", ls="none", ms=7, color=m.colour, label="accepted (%d)" % n_acc),
        Line2D([], [], marker="x", ls="none", ms=6, color="red", label="rejected (%d)" % (n_formed - n_acc)),
        plt.Rectangle((0, 0), 1, 1, facecolor="0.85", edgecolor="0.35", label="+-3 innovation sigma"),
    ]
    # The counts by reason were a second title line; they are the legend's last row now (the title is one line).
    handles.append(Line2D([], [], color="none", label=counts_text(n_formed, n_acc, rej, notf)))
    if sym:
        handles.append(Line2D([], [], color="none", label="symlog on ch %s: linear inside the median 3 sigma"
                              % ", ".join(sym)))
    fig.suptitle("Innovations of %s%s (filter %s)" % (short(m.label), suffix, m.info.get("filter", "?")),
                 fontsize=10.5)
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.09, 1, 1))
    save(fig, path, summary, written)


def chi2_3_cdf(x):
    # Chi-square with 3 degrees of freedom: P(x) = erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2).
    return math.erf(math.sqrt(x / 2.0)) - math.sqrt(2.0 * x / math.pi) * math.exp(-x / 2.0)


def chi2_3_quantile(p):
    lo, hi = 0.0, 100.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if chi2_3_cdf(mid) < p:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def fig_nees(m, path, summary, mode, written):
    lo, hi = chi2_3_quantile(0.025), chi2_3_quantile(0.975)
    fig, axes = plt.subplots(2, 1, figsize=(11, 6.6), sharex=True)
    e = m.errors
    for ax, col, what, key in ((axes[0], "nees_attitude", "attitude", "mean_nees_attitude"),
                               (axes[1], "nees_position", "position", "mean_nees_position")):
        v = e.get(col, np.full(nrows(e), np.nan))
        ok = np.isfinite(v) & (v > 0)
        if ok.any():
            ax.plot(e["t_s"][ok], v[ok], color=m.colour, lw=0.9)
            if mode == "linear":
                ax.set_ylim(0.0, max(float(v[ok].max()), hi) * 1.1)
            else:
                ax.set_yscale("log")
                ylo, yhi = min(float(v[ok].min()), lo) / 2, max(float(v[ok].max()), hi) * 2
                ax.set_ylim(ylo, yhi)
                log_ticks(ax, ylo, yhi)
            inside = float(np.mean((v[ok] >= lo) & (v[ok] <= hi)))
            mean = m.info.get(key)
            mean_txt = ("%.3g" % mean) if isinstance(mean, (int, float)) else "%.3g" % float(np.mean(v[ok]))
            ax.set_title("%s: mean NEES %s (consistent: 3), %.0f %% of epochs inside the 95 %% interval"
                         % (what, mean_txt, 100 * inside), fontsize=10)
        else:
            empty_axes_note(ax, "no NEES (no covariance)")
        ax.axhspan(lo, hi, color="green", alpha=0.12, lw=0)
        ax.axhline(lo, color="green", ls="--", lw=0.9)
        ax.axhline(hi, color="green", ls="--", lw=0.9)
        ax.axhline(3.0, color="k", ls=":", lw=0.9)
        ax.set_ylabel("NEES %s (-)%s" % (what, "" if mode == "linear" else ", log"))
        ax.grid(True, which="major", alpha=0.3)
    axes[1].set_xlabel("time (s)")
    fig.suptitle("NEES of %s (filter %s)" % (short(m.label), m.info.get("filter", "?")), fontsize=11)
    handles = [Line2D([], [], color=m.colour, lw=1.5, label="NEES (3 degrees of freedom)"),
               plt.Rectangle((0, 0), 1, 1, facecolor=(0, 0.5, 0, 0.12), edgecolor="green", ls="--",
                             label="chi2(3) 95 %% interval [%.3f, %.2f]" % (lo, hi)),
               Line2D([], [], color="k", ls=":", lw=1.0, label="expected value 3")]
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False, fontsize=9)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    save(fig, path, summary, written)


# ----------------------------------------------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(
        prog="slvnav_plot.py",
        description="Figures of a `slvnav compare` output folder (Wang et al. 2019, Figures 5-7), written as PNG "
                    "into OUTPUT_FOLDER/figures/.")
    ap.add_argument("folder", metavar="OUTPUT_FOLDER", help="folder written by `slvnav compare ... --out`")
    ap.add_argument("--methods", default="", help="comma-separated method names to plot (default: all)")
    ap.add_argument("--out", default="", help="folder for the PNGs (default: OUTPUT_FOLDER/figures)")
    # Linear is the default because the engine calls the script with the folder only (engine/src/main.cpp,
    # draw_figures) and a reviewer reads linear axes; --log is for a run whose methods span decades.
    ap.add_argument("--scale", choices=("linear", "auto", "log"), default="linear",
                    help="y axes: linear (default); auto: log/symlog on the panels whose values span decades; "
                         "log: log/symlog on every panel that has one")
    ap.add_argument("--log", dest="scale", action="store_const", const="auto",
                    help="the same as --scale auto: log/symlog where a panel's values span decades")
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1),
                    help="worker processes drawing figures in parallel (default: min(2, CPUs))")
    args = ap.parse_args(argv)

    try:
        summary = load_summary(args.folder)
    except NotSlvnavFolder as exc:
        sys.stderr.write("slvnav_plot: error: not a slvnav output folder: %s "
                         "(expected summary.json with \"methods\", written by `slvnav compare CONFIG --out "
                         "FOLDER`)\n" % exc)
        return 2

    all_names = list(summary["methods"].keys())
    if args.methods:
        chosen = [s.strip() for s in args.methods.split(",") if s.strip()]
        unknown = [c for c in chosen if c not in summary["methods"]]
        if unknown:
            sys.stderr.write("slvnav_plot: error: unknown method(s) %s; the folder has: %s\n"
                             % (", ".join(unknown), ", ".join(all_names) or "(none)"))
            return 2
    else:
        chosen = all_names
    if not chosen:
        sys.stderr.write("slvnav_plot: error: '%s' has no methods\n" % args.folder)
        return 2

    colours = assign_colours(all_names)
    # Every method is read (a kalman_filter method gives the nominal noise of the others even when not plotted).
    by_name = {}
    for n in all_names:
        m = Method(n, summary["methods"][n], args.folder)
        m.colour = colours[n]
        by_name[n] = m
    methods = [by_name[n] for n in chosen]

    out = args.out or os.path.join(args.folder, "figures")
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as exc:
        sys.stderr.write("slvnav_plot: error: cannot create '%s': %s\n" % (out, exc))
        return 2

    plt.rcParams.update({"font.size": 9, "axes.titlesize": 10, "legend.fontsize": 9})
    notes = []
    tasks = []  # (function, positional arguments before the trailing `written` list)
    singles = [m for m in methods if not m.filtered]
    filters = [m for m in methods if m.filtered]
    if singles:
        tasks.append((fig_time_series, (singles, "Single navigation systems: attitude and position error (cf. Figure 6)",
                                        os.path.join(out, "fig6_single_systems.png"), summary, args.scale)))
    else:
        notes.append("no method without a filter: fig6_single_systems.png not written")
    if filters:
        tasks.append((fig_time_series, (filters, "Filtered methods: attitude and position error (cf. Figure 7)",
                                        os.path.join(out, "fig7_filters.png"), summary, args.scale)))
    else:
        notes.append("no filtered method: fig7_filters.png not written")
    tasks.append((fig_mean_rmse, (methods, os.path.join(out, "fig5_mean_rmse.png"), summary, args.scale)))
    reference = read_csv(os.path.join(args.folder, "reference.csv"))
    if nrows(reference) and "east_m" in reference and "north_m" in reference and topdown_frame(
            reference["east_m"], reference["north_m"]) is not None:
        drawn = []
        for m in methods:
            traj = read_csv(os.path.join(args.folder, m.name, "trajectory.csv"))
            if nrows(traj) and "east_m" in traj and "north_m" in traj:
                drawn.append((m, traj))
            else:
                notes.append("%s: no trajectory.csv data, left out of trajectory_topdown.png" % m.name)
        tasks.append((fig_topdown, (reference, drawn, os.path.join(out, "trajectory_topdown.png"), summary)))
    else:
        notes.append("no reference.csv with east_m, north_m: trajectory_topdown.png not written")
    scored = [m for m in methods if trajectory_metrics(m) is not None]
    if scored:
        tasks.append((fig_trajectory_metrics, (scored, os.path.join(out, "trajectory_metrics.png"), summary,
                                               args.scale)))
    else:
        notes.append("no method with trajectory_metrics in summary.json: trajectory_metrics.png not written")
    for m in filters:
        stem = file_stem(m.name)
        if m.has_updates():
            blocks = update_blocks(m)
            for aiding, mask in blocks.items():
                if block_dim(m.updates, mask) == 0:
                    notes.append("%s aiding %d: no formed measurement, no noise/innovation figure" % (m.name, aiding))
                    continue
                tag = "_aiding%d" % aiding if len(blocks) > 1 else ""
                suffix = " (aiding %d)" % aiding if len(blocks) > 1 else ""
                tasks.append((fig_noise, (m, aiding, mask, suffix, os.path.join(out, "noise_%s%s.png" % (stem, tag)),
                                          summary, by_name, args.scale)))
                tasks.append((fig_innovations, (m, aiding, mask, suffix,
                                                os.path.join(out, "innovations_%s%s.png" % (stem, tag)), summary,
                                                args.scale)))
        else:
            notes.append("%s: no updates.csv data, no noise/innovation figure" % m.name)
        if m.has_errors() and ("nees_attitude" in m.errors or "nees_position" in m.errors):
            tasks.append((fig_nees, (m, os.path.join(out, "nees_%s.png" % stem), summary, args.scale)))
        else:
            notes.append("%s: no errors.csv data, no NEES figure" % m.name)
    for n in notes:
        sys.stderr.write("slvnav_plot: note: %s\n" % n)
    written, failures = run_tasks(tasks, args.jobs)
    for p in written:
        print(p)
    for f in failures:
        sys.stderr.write("slvnav_plot: error: %s\n" % f)
    return 1 if failures else 0


_TASKS = []


def _run_one(index):
    """Draws one figure; returns (paths written, error text or None). Runs in a forked worker or in-process."""
    fn, fargs = _TASKS[index]
    written = []
    try:
        fn(*fargs, written)
        return written, None
    except Exception:  # one broken figure must not hide the others; the traceback names the cause
        import traceback

        plt.close("all")
        png = next((a for a in fargs if isinstance(a, str) and a.endswith(".png")), fn.__name__)
        return written, "%s failed:\n%s" % (png, traceback.format_exc())


def run_tasks(tasks, jobs):
    """Each figure costs ~0.4 s of CPU, nearly all inside matplotlib, so figures are drawn in `jobs` forked worker
    processes (the data is inherited, nothing is pickled but the figure index and the result)."""
    _TASKS[:] = tasks
    results = None
    if jobs > 1 and len(tasks) > 1:
        try:
            import multiprocessing as mp
            from concurrent.futures import ProcessPoolExecutor
            from concurrent.futures.process import BrokenProcessPool

            # A worker that dies (not an exception: those come back as results) raises BrokenProcessPool here
            # instead of hanging, and the figures are then drawn in this process.
            with ProcessPoolExecutor(max_workers=min(jobs, len(tasks)), mp_context=mp.get_context("fork")) as pool:
                results = list(pool.map(_run_one, range(len(tasks))))
        except (OSError, ValueError, ImportError, BrokenProcessPool):
            results = None  # no fork (or no /dev/shm): draw in this process
    if results is None:
        results = [_run_one(i) for i in range(len(tasks))]
    written = [p for paths, _ in results for p in paths]
    failures = [err for _, err in results if err]
    return written, failures


if __name__ == "__main__":
    sys.exit(main())
