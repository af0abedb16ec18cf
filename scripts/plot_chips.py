#!/usr/bin/python3
"""Chip kicks (or hops off a wall) seen at their ground projections, followed in 3D.

Top: the ball's height, truth against vigil's estimate (from `vigil replay
--csv`). Bottom: the horizontal error of vigil, of vigil with chip tracking
switched off (a second replay with `chips.enabled: false`), and of the raw
detections when a truth_ball.csv (grSim captures) is given.

    /usr/bin/python3 scripts/plot_chips.py --csv OUT.csv --truth CAPTURE.sim_ball.csv \
        [--baseline OFF.csv] [--detections CAPTURE.truth_ball.csv] [--from 3 --to 8] --out chips.png
"""
import argparse
import csv
import math

import find_matplotlib  # noqa: F401  (re-runs under Debian's python3 when this one lacks matplotlib)
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def last_output_per_frame(path):
    rows = {}
    with open(path) as f:
        for r in csv.DictReader(f):
            if r["ball_present"] == "1":
                rows[int(r["frame_number"])] = r
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--csv", required=True)
    ap.add_argument("--truth", required=True)
    ap.add_argument("--baseline")
    ap.add_argument("--baseline-label", default="vigil, chips off (rolling model only)")
    ap.add_argument("--detections")
    ap.add_argument("--from", dest="t_from", type=float, default=-1e9)
    ap.add_argument("--to", dest="t_to", type=float, default=1e9)
    ap.add_argument("--out", required=True)
    a = ap.parse_args()

    truth = {}
    with open(a.truth) as f:
        for r in csv.DictReader(f):
            t = float(r["t_capture_s"])
            if a.t_from <= t <= a.t_to:
                truth[int(r["frame_number"])] = (t, float(r["x_mm"]), float(r["y_mm"]), float(r["z_mm"]))
    frames = sorted(truth)
    est = last_output_per_frame(a.csv)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 6.5), sharex=True)
    top.plot([truth[k][0] for k in frames], [truth[k][3] for k in frames], color="black", lw=1.5, label="truth")
    te = [k for k in frames if k in est]
    top.plot([truth[k][0] for k in te], [float(est[k]["z_m"]) * 1000 for k in te], color="tab:blue", lw=1.2,
             label="vigil (from ground projections)")
    top.set_ylabel("height of the ball centre (mm)")
    top.legend(loc="upper right")

    def err(rows):
        ks = [k for k in frames if k in rows]
        return [truth[k][0] for k in ks], [
            math.hypot(float(rows[k]["x_m"]) * 1000 - truth[k][1], float(rows[k]["y_m"]) * 1000 - truth[k][2]) for k in ks]

    if a.detections:
        t, e = [], []
        with open(a.detections) as f:
            for r in csv.DictReader(f):
                k = int(r["frame_number"])
                if k in truth:
                    t.append(truth[k][0])
                    e.append(math.hypot(float(r["meas_x_mm"]) - truth[k][1], float(r["meas_y_mm"]) - truth[k][2]))
        bottom.scatter(t, e, s=4, color="tab:gray", label="raw detections", zorder=1)
    if a.baseline:
        t, e = err(last_output_per_frame(a.baseline))
        bottom.plot(t, e, color="tab:orange", lw=1.0, label=a.baseline_label)
    t, e = err(est)
    bottom.plot(t, e, color="tab:blue", lw=1.2, label="vigil")
    bottom.set_yscale("log")
    bottom.set_ylabel("horizontal error (mm)")
    bottom.set_xlabel("t_capture (s)")
    bottom.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


if __name__ == "__main__":
    main()
