#!/usr/bin/env python3
"""Where a lost-frame run's error lies: by the time since the truth's last
velocity jump, and across the motion by the truth's speed.

  vigil experiment lost-frames --capture PREFIX --runs 1 --shares 0 \
      --series RUN.csv --series-share 0
  python3 scripts/lost_frames_bins.py RUN.csv PREFIX.sim_ball.csv

Prints, for vigil and floor_noisy on the scored frames: the median error
by time since the last jump of the truth's velocity (more than 0.4 m/s
between rows: a kick, a touch, a bounce), and the spread of the error
across the motion (which no deceleration model moves) by speed.
"""
import argparse
import csv
import statistics as st


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run", help="the --series CSV of vigil experiment lost-frames")
    ap.add_argument("truth", help="the capture's PREFIX.sim_ball.csv")
    a = ap.parse_args()
    truth = [(float(r["t_capture_s"]), float(r["vx_mm_s"]), float(r["vy_mm_s"])) for r in csv.DictReader(open(a.truth))]
    jumps = [t1 for (t0, vx0, vy0), (t1, vx1, vy1) in zip(truth, truth[1:]) if ((vx1 - vx0) ** 2 + (vy1 - vy0) ** 2) ** 0.5 > 400]
    rows = [r for r in csv.DictReader(open(a.run)) if r["scored"] == "1"]
    k = 0
    since, speed, err, cross = [], [], {"vigil": [], "floor_noisy": []}, {"vigil": [], "floor_noisy": []}
    for r in rows:
        t = float(r["t_s"])
        while k + 1 < len(truth) and truth[k + 1][0] <= t + 1e-6:
            k += 1
        vx, vy = truth[k][1], truth[k][2]
        s = (vx * vx + vy * vy) ** 0.5
        before = [j for j in jumps if j <= t + 1e-6]
        since.append(t - before[-1] if before else 99.0)
        speed.append(s)
        for m in err:
            ex = 1000 * (float(r[m + "_x_m"]) - float(r["truth_x_m"]))
            ey = 1000 * (float(r[m + "_y_m"]) - float(r["truth_y_m"]))
            err[m].append((ex * ex + ey * ey) ** 0.5)
            cross[m].append((ex * vy - ey * vx) / s if s > 1 else float("nan"))
    print(f"{len(jumps)} velocity jumps in the truth, {len(rows)} scored frames")
    print("median error by time since the last jump (s), mm:")
    for lo, hi in [(0, 0.1), (0.1, 0.35), (0.35, 0.75), (0.75, 2.0), (2.0, 1e9)]:
        idx = [i for i, x in enumerate(since) if lo <= x < hi]
        if idx:
            print(f"  {lo:4.2f}-{min(hi, 99):5.2f}  n={len(idx):5d}  " +
                  "  ".join(f"{m} {st.median(err[m][i] for i in idx):.2f}" for m in err))
    print("spread (std) of the error across the motion by speed (mm/s), mm:")
    for lo, hi in [(300, 800), (800, 1500), (1500, 3000), (3000, 9000)]:
        idx = [i for i, x in enumerate(speed) if lo < x <= hi]
        if len(idx) > 1:
            print(f"  {lo:4d}-{hi:4d}  n={len(idx):5d}  " +
                  "  ".join(f"{m} {st.pstdev(cross[m][i] for i in idx):.2f}" for m in cross))


if __name__ == "__main__":
    main()
