#!/usr/bin/python3
"""Plot a tracked ball against the truth: a field view and the error over time.

    vigil replay CAPTURE.log --out /tmp/t.log --csv balls.csv
    /usr/bin/python3 scripts/plot_tracks.py balls.csv CAPTURE.sim_ball.csv \
        --out docs/images/tracks_passes.png [--title passes]

balls.csv is `vigil replay --csv` (SI units, one row per output; the last
output of each instant counts), the truth is NAME.sim_ball.csv (mm). The
field outline is the 12 x 9 m Division A field.
"""
import argparse
import bisect
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.patches as patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def read_tracks(path):
    """{t: (x_m, y_m) or None}, the last output per instant, sorted by t."""
    last = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t = round(float(row["t_s"]), 4)
            if row["ball_present"] == "1":
                last[t] = (float(row["x_m"]), float(row["y_m"]))
            else:
                last[t] = None
    return sorted(last.items())


def read_truth(path):
    out = []
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            out.append((float(row["t_capture_s"]), float(row["x_mm"]) / 1e3, float(row["y_mm"]) / 1e3))
    out.sort()
    return out


def draw_field(ax, length=12.0, width=9.0, boundary=0.3):
    hl, hw = length / 2, width / 2
    green = patches.Rectangle((-hl - boundary, -hw - boundary), length + 2 * boundary, width + 2 * boundary,
                              facecolor="#2e7d32", alpha=0.15, edgecolor="none")
    ax.add_patch(green)
    line = dict(fill=False, edgecolor="0.35", linewidth=1)
    ax.add_patch(patches.Rectangle((-hl, -hw), length, width, **line))
    ax.plot([0, 0], [-hw, hw], color="0.35", linewidth=1)
    ax.add_patch(patches.Circle((0, 0), 0.5, **line))
    pd, pw = 1.8, 3.6  # Division A penalty area
    for s in (-1, 1):
        x0 = s * hl - (pd if s > 0 else 0)
        ax.add_patch(patches.Rectangle((x0, -pw / 2), pd, pw, **line))
        gx = s * hl
        ax.plot([gx, gx + s * 0.18, gx + s * 0.18, gx], [-0.9, -0.9, 0.9, 0.9], color="0.2", linewidth=1.5)
    ax.set_xlim(-hl - 0.6, hl + 0.6)
    ax.set_ylim(-hw - 0.6, hw + 0.6)
    ax.set_aspect("equal")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("balls_csv", help="vigil replay --csv output")
    ap.add_argument("truth_csv", help="NAME.sim_ball.csv (mm)")
    ap.add_argument("--out", required=True, help="output PNG")
    ap.add_argument("--title", help="title (default: the truth file's capture name)")
    ap.add_argument("--placement-jump", type=float, default=0.3,
                    help="a truth jump longer than this (m) between rows is a placement")
    ap.add_argument("--tolerance", type=float, default=0.002, help="max |t_track - t_truth| to pair, s")
    a = ap.parse_args()

    tracks = read_tracks(a.balls_csv)
    truth = read_truth(a.truth_csv)
    if not tracks or not truth:
        sys.exit("empty input")
    name = a.title or os.path.basename(a.truth_csv).split(".")[0]

    truth_t = [t for t, _, _ in truth]
    t_err, err, t_missing = [], [], []
    for t, p in tracks:
        k = bisect.bisect_left(truth_t, t)
        best = None
        for j in (k - 1, k):
            if 0 <= j < len(truth) and abs(truth_t[j] - t) <= a.tolerance:
                if best is None or abs(truth_t[j] - t) < abs(truth_t[best] - t):
                    best = j
        if best is None:
            continue
        if p is None:
            t_missing.append(t)
            continue
        t_err.append(t)
        err.append(1e3 * math.hypot(p[0] - truth[best][1], p[1] - truth[best][2]))

    t0 = truth_t[0]
    fig = plt.figure(figsize=(13, 5.2))
    gs = fig.add_gridspec(1, 2, width_ratios=[1.25, 1])
    ax_f = fig.add_subplot(gs[0])
    draw_field(ax_f)
    # The truth line is broken where the ball was moved by hand (placements).
    tx, ty, jumps = [], [], []
    for k, (_, x, y) in enumerate(truth):
        if k and math.hypot(x - truth[k - 1][1], y - truth[k - 1][2]) > a.placement_jump:
            tx.append(math.nan)
            ty.append(math.nan)
            jumps.append((x, y))
        tx.append(x)
        ty.append(y)
    ax_f.plot(tx, ty, color="black", linewidth=0.8, label="truth", zorder=5)
    if jumps:
        ax_f.scatter([x for x, _ in jumps], [y for _, y in jumps], marker="x", s=40, color="tab:purple", zorder=4,
                     label=f"placed here ({len(jumps)})")
    xs = [p[0] for _, p in tracks if p is not None]
    ys = [p[1] for _, p in tracks if p is not None]
    ax_f.scatter(xs, ys, s=2, color="tab:red", alpha=0.6, label="vigil primary ball", zorder=3)
    ax_f.scatter([truth[0][1]], [truth[0][2]], marker="o", s=30, color="black", zorder=4, label="start")
    allx = [v for v in tx if math.isfinite(v)] + xs
    ally = [v for v in ty if math.isfinite(v)] + ys
    ax_f.set_xlim(min(-6.6, min(allx) - 0.2), max(6.6, max(allx) + 0.2))
    ax_f.set_ylim(min(-5.1, min(ally) - 0.2), max(5.1, max(ally) + 0.2))
    ax_f.set_xlabel("x (m)")
    ax_f.set_ylabel("y (m)")
    ax_f.set_title("field view")
    leg = ax_f.legend(loc="upper right", fontsize=8)
    for h in leg.legend_handles if hasattr(leg, "legend_handles") else leg.legendHandles:
        if hasattr(h, "set_sizes"):
            h.set_sizes([20])

    ax_e = fig.add_subplot(gs[1])
    ax_e.plot([t - t0 for t in t_err], err, color="tab:red", linewidth=0.8)
    if t_missing:
        top = max(err) if err else 1.0
        ax_e.scatter([t - t0 for t in t_missing], [top] * len(t_missing), marker="|", color="0.3",
                     label=f"no ball ({len(t_missing)} instants)")
        ax_e.legend(loc="upper right", fontsize=8)
    ax_e.set_yscale("log")
    ax_e.set_xlabel("t - t_first (s)")
    ax_e.set_ylabel("primary ball error (mm)")
    if err:
        s = sorted(err)
        med = s[len(s) // 2]
        rmse = math.sqrt(sum(e * e for e in err) / len(err))
        within = 100.0 * sum(1 for e in err if e <= 100.0) / (len(err) + len(t_missing))
        ax_e.set_title(f"error over time\nrmse {rmse:.1f} mm, median {med:.1f} mm, within 100 mm {within:.2f} %",
                       fontsize=10)
    ax_e.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{name}: tracked primary ball vs truth")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    fig.savefig(a.out, dpi=120)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
