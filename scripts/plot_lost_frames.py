#!/usr/bin/python3
"""Plot the lost-frame experiment (vigil experiment lost-frames --csv ...).

Two panels against the share of lost frames, vigil beside the naive
"hold the last position" baseline and, when the CSV has its rows, the
causal oracle floor (method "floor", grey and dashed: the truth continued
from the last event seen, a tracker that only uses the past and foresees
all but the kicks and touches it has not seen; src/vigil/ssl/eval/lost_frames.h)
and the noisy floor (method "floor_noisy", dotted: it also knows each kick's
instant and point, but learns the kick's velocity from the noisy sightings):
the mean error of the primary ball on the deleted frames (mm, log scale)
and the share of all frames with the ball within 100 mm. Error bars are the across-run standard
deviation (the columns mean_deleted_std_m and within_100mm_std when
present).

    /usr/bin/python3 scripts/plot_lost_frames.py lost_frames.csv \
        --out docs/images/lost_frames_passes.png [--capture passes]

Writes OUT (PNG) and the same figure as SVG beside it.
"""
import argparse
import csv
import math
import os
import sys

import find_matplotlib  # noqa: F401  (re-runs under Debian's python3 when this one lacks matplotlib)
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

LABELS = {
    "vigil": "vigil (tracker)",
    "hold_last": "hold last position",
    "floor": "causal floor (oracle)",
    "floor_noisy": "noisy floor (oracle, noisy sightings)",
}
STYLES = {
    "vigil": dict(color="tab:blue", marker="o"),
    "hold_last": dict(color="tab:orange", marker="s"),
    "floor": dict(color="0.45", marker="^", linestyle="--"),
    "floor_noisy": dict(color="0.2", marker="v", linestyle=":"),
}
KNOWN = ("vigil", "hold_last", "floor", "floor_noisy")


def number(row, key):
    v = row.get(key, "")
    try:
        return float(v)
    except ValueError:
        return math.nan


def read(path):
    by_method = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f):
            by_method.setdefault(row["method"], []).append(row)
    for rows in by_method.values():
        rows.sort(key=lambda r: float(r["share"]))
    return by_method


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("csv", help="CSV written by vigil experiment lost-frames --csv")
    ap.add_argument("--out", required=True, help="output PNG; an SVG is written beside it")
    ap.add_argument("--capture", help="capture name for the title (default: from the CSV file name)")
    ap.add_argument("--no-svg", action="store_true", help="PNG only")
    a = ap.parse_args()

    data = read(a.csv)
    if not data:
        sys.exit(f"{a.csv}: no rows")
    capture = a.capture or os.path.splitext(os.path.basename(a.csv))[0]
    runs = sorted({r["runs"] for rows in data.values() for r in rows})

    fig, (ax_e, ax_w) = plt.subplots(1, 2, figsize=(12, 4.8))
    order = [m for m in KNOWN if m in data] + [m for m in data if m not in KNOWN]
    width = 0.006  # shift the methods apart a little so the bars do not overlap
    for k, m in enumerate(order):
        rows = data[m]
        dx = (k - (len(order) - 1) / 2) * width
        share = [100 * (float(r["share"]) + dx) for r in rows]
        style = STYLES.get(m, {})
        label = LABELS.get(m, m)

        pts = [(s, 1e3 * number(r, "mean_deleted_m"), 1e3 * number(r, "mean_deleted_std_m")) for s, r in zip(share, rows)]
        pts = [(s, e, sd) for s, e, sd in pts if math.isfinite(e) and e > 0]
        if pts:
            xs, ys, sds = zip(*pts)
            sds = [sd if math.isfinite(sd) else 0.0 for sd in sds]
            lower = [min(sd, 0.95 * y) for y, sd in zip(ys, sds)]  # keep the log axis positive
            ax_e.errorbar(xs, ys, yerr=[lower, sds], capsize=3, linewidth=1.5, markersize=4, label=label, **style)

        ws = [100 * number(r, "within_100mm") for r in rows]
        wsd = [100 * number(r, "within_100mm_std") for r in rows]
        wsd = [v if math.isfinite(v) else 0.0 for v in wsd]
        ax_w.errorbar(share, ws, yerr=wsd, capsize=3, linewidth=1.5, markersize=4, label=label, **style)

    ax_e.set_yscale("log")
    ax_e.set_xlabel("lost frames (%)")
    ax_e.set_ylabel("mean error on the deleted frames (mm)")
    ax_e.set_title("ball position error where the detections were lost")
    ax_e.grid(True, which="both", alpha=0.3)
    ax_e.legend()
    ax_w.set_xlabel("lost frames (%)")
    ax_w.set_ylabel("frames with the ball within 100 mm (%)")
    ax_w.set_title("all frames (a missing ball counts as not within)")
    ax_w.set_ylim(0, 102)
    ax_w.grid(True, alpha=0.3)
    ax_w.legend(loc="lower left")
    for ax in (ax_e, ax_w):
        ax.set_xlim(-2, 97)
    fig.suptitle(f"Lost-frame experiment on {capture}: {', '.join(runs)} runs per share "
                 f"(error bars: across-run std)")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
    fig.savefig(a.out, dpi=120)
    if not a.no_svg:
        fig.savefig(os.path.splitext(a.out)[0] + ".svg")
    print(f"wrote {a.out}" + ("" if a.no_svg else f" and {os.path.splitext(a.out)[0]}.svg"))


if __name__ == "__main__":
    main()
