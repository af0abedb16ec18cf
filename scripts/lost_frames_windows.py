#!/usr/bin/python3
"""Where a lost-frame run's squared error falls, by window of time.

Reads one run's series (vigil experiment lost-frames ... --series RUN.csv
--series-share P) and prints, for the windows where vigil's squared error
exceeds the noisy floor's (floor_noisy) the most, each window's share of
vigil's and the floor's total squared error; then the share carried by
vigil's "steady" frames (error below --steady-mm) and their RMS.

    /usr/bin/python3 scripts/lost_frames_windows.py RUN.csv [--window 0.5] [--top 15] [--steady-mm 8]
"""
import argparse
import csv
import math
import sys


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("series", help="CSV written by vigil experiment lost-frames --series")
    ap.add_argument("--window", type=float, default=0.5, help="window length, s (default 0.5)")
    ap.add_argument("--top", type=int, default=15, help="windows to list (default 15)")
    ap.add_argument("--steady-mm", type=float, default=8.0, help="vigil errors below this are steady (default 8)")
    ap.add_argument("--other", default="floor_noisy", help="method to compare with (default floor_noisy)")
    a = ap.parse_args()

    windows = {}
    total = {"vigil": 0.0, a.other: 0.0}
    steady_sq, steady_n = 0.0, 0
    with open(a.series, newline="") as f:
        for row in csv.DictReader(f):
            if row["scored"] != "1" or not row["vigil_error_m"] or not row[a.other + "_error_m"]:
                continue
            v = (1e3 * float(row["vigil_error_m"])) ** 2
            o = (1e3 * float(row[a.other + "_error_m"])) ** 2
            k = math.floor(float(row["t_s"]) / a.window)
            w = windows.setdefault(k, [0.0, 0.0])
            w[0] += v
            w[1] += o
            total["vigil"] += v
            total[a.other] += o
            if v < a.steady_mm ** 2:
                steady_sq += v
                steady_n += 1
    if not windows:
        sys.exit(f"{a.series}: no scored rows with both estimates")
    print(f"window (s)      vigil sq. error (share)   {a.other} sq. error (share)")
    for k, (v, o) in sorted(windows.items(), key=lambda kv: kv[1][1] - kv[1][0])[: a.top]:
        print(f"{k * a.window:6.1f}-{(k + 1) * a.window:<6.1f}  {v:10.0f} mm^2 ({100 * v / total['vigil']:4.1f} %)"
              f"   {o:10.0f} mm^2 ({100 * o / total[a.other]:4.1f} %)")
    rms = math.sqrt(steady_sq / steady_n) if steady_n else float("nan")
    print(f"steady frames (vigil < {a.steady_mm:g} mm): {steady_n}, {100 * steady_sq / total['vigil']:.1f} % of "
          f"vigil's squared error, RMS {rms:.2f} mm")


if __name__ == "__main__":
    main()
