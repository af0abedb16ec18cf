#!/usr/bin/python3
"""Plot a tracked ball against the truth: a field view and the error over time.

    vigil replay CAPTURE.log --out tracked.log --csv balls.csv [--csv-robots robots.csv]
    /usr/bin/python3 scripts/plot_tracks.py balls.csv CAPTURE.sim_ball.csv \
        --out docs/images/tracks_passes.png [--title passes] \
        [--robots robots.csv --truth-robots CAPTURE.sim_robots.csv --robots-out robots.png]

balls.csv is `vigil replay --csv` (SI units, one row per output; the last
output of each instant counts), the truth is NAME.sim_ball.csv (mm). With
--robots, a second figure shows every robot's track against its truth and
the robots' position error over time. The field outline is the 12 x 9 m
Division A field.
"""
import argparse
import bisect
import csv
import math
import os
import sys

import find_matplotlib  # noqa: F401  (re-runs under Debian's python3 when this one lacks matplotlib)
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


def read_robot_tracks(path):
    """{t: {(team, id): (x_m, y_m)}}, the last output per instant."""
    last = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            t = round(float(row["t_s"]), 4)
            seen = last.setdefault(t, {})
            seen[(row["team"], int(row["robot_id"]))] = (float(row["x_m"]), float(row["y_m"]))
    return sorted(last.items())


def read_robot_truth(path):
    """{(team, id): ([t], [x_m], [y_m])}, sorted by t."""
    rows = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            rows.setdefault((row["team"], int(row["id"])), []).append(
                (float(row["t_capture_s"]), float(row["x_mm"]) / 1e3, float(row["y_mm"]) / 1e3))
    out = {}
    for key, r in rows.items():
        r.sort()
        out[key] = ([t for t, _, _ in r], [x for _, x, _ in r], [y for _, _, y in r])
    return out


def nearest(ts, t, tolerance):
    """Index of the element of the sorted ts nearest t, if within tolerance."""
    k = bisect.bisect_left(ts, t)
    best = None
    for j in (k - 1, k):
        if 0 <= j < len(ts) and abs(ts[j] - t) <= tolerance:
            if best is None or abs(ts[j] - t) < abs(ts[best] - t):
                best = j
    return best


def plot_robots(a):
    tracks = read_robot_tracks(a.robots)
    truth = read_robot_truth(a.truth_robots)
    if not tracks or not truth:
        sys.exit("empty robot input")
    name = a.title or os.path.basename(a.truth_robots).split(".")[0]
    team_colour = {"yellow": "#c9a300", "blue": "tab:blue"}

    fig = plt.figure(figsize=(13, 5.2))
    gs = fig.add_gridspec(1, 2, width_ratios=[1.25, 1])
    ax_f = fig.add_subplot(gs[0])
    draw_field(ax_f)
    for (team, rid), (ts, xs, ys) in sorted(truth.items()):
        ax_f.plot(xs, ys, color="black", linewidth=0.5, alpha=0.7, zorder=4)
    est = {}
    for _, robots in tracks:
        for key, p in robots.items():
            est.setdefault(key, []).append(p)
    for (team, rid), ps in sorted(est.items()):
        ax_f.scatter([p[0] for p in ps], [p[1] for p in ps], s=1, alpha=0.35, color=team_colour.get(team, "tab:red"),
                     zorder=3)
    ax_f.plot([], [], color="black", linewidth=0.8, label="truth")
    for team, c in team_colour.items():
        if any(k[0] == team for k in est):
            ax_f.scatter([], [], s=12, color=c, label=f"vigil, {team} robots")
    ax_f.legend(loc="upper right", fontsize=8)
    ax_f.set_xlabel("x (m)")
    ax_f.set_ylabel("y (m)")
    ax_f.set_title(f"field view: {len(truth)} robots")

    # Per instant: the median and the largest error over the robots seen.
    t0 = min(ts[0] for ts, _, _ in truth.values())
    t_plot, med, worst = [], [], []
    errors = []
    for t, robots in tracks:
        e = []
        for key, p in robots.items():
            if key not in truth:
                continue
            ts, xs, ys = truth[key]
            j = nearest(ts, t, a.tolerance)
            if j is not None:
                e.append(1e3 * math.hypot(p[0] - xs[j], p[1] - ys[j]))
        if e:
            e.sort()
            t_plot.append(t - t0)
            med.append(max(e[len(e) // 2], 1e-3))  # keep the log axis finite for noise-free captures
            worst.append(max(e[-1], 1e-3))
            errors.extend(e)
    ax_e = fig.add_subplot(gs[1])
    ax_e.plot(t_plot, worst, color="tab:orange", linewidth=0.6, label="worst robot")
    ax_e.plot(t_plot, med, color="tab:green", linewidth=0.8, label="median robot")
    ax_e.set_yscale("log")
    ax_e.set_xlabel("t - t_first (s)")
    ax_e.set_ylabel("robot position error (mm)")
    if errors:
        errors.sort()
        rmse = math.sqrt(sum(x * x for x in errors) / len(errors))
        ax_e.set_title(f"error over time\nall robots: rmse {rmse:.1f} mm, median {errors[len(errors) // 2]:.1f} mm",
                       fontsize=10)
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend(loc="upper right", fontsize=8)
    fig.suptitle(f"{name}: tracked robots vs truth")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(a.robots_out)), exist_ok=True)
    fig.savefig(a.robots_out, dpi=110)
    plt.close(fig)
    print(f"wrote {a.robots_out}")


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
    ap.add_argument("--robots", help="vigil replay --csv-robots output")
    ap.add_argument("--truth-robots", help="NAME.sim_robots.csv (mm)")
    ap.add_argument("--robots-out", help="output PNG of the robot figure")
    a = ap.parse_args()
    robot_args = [a.robots, a.truth_robots, a.robots_out]
    if any(robot_args) and not all(robot_args):
        ap.error("--robots, --truth-robots and --robots-out go together")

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
    ax_e.axhline(100.0, color="0.4", linewidth=0.8, linestyle="--", label="100 mm")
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
    plt.close(fig)
    print(f"wrote {a.out}")
    if a.robots:
        plot_robots(a)


if __name__ == "__main__":
    main()
