#!/usr/bin/python3
"""How smooth is a rendered juggle's truth, and what do model-free
smoothers reach on its raw triangulations? A yardstick for the juggling
sensor's "estimate / raw" ratio where no oracle floor exists (the real
recording: its flights are no g-parabolas).

    /usr/bin/python3 scripts/stereo_local_fits.py DIR TAG

DIR is a `vigil sim juggle` render (truth_1khz.csv with in_flight), TAG the
prefix of `vigil stereo --points DIR/TAG.points.csv`. On the confirmed track
points with a raw triangulation (paired with the nearest true ball, within
50 mm, the truth interpolated to the field time), it prints:
  - the raw triangulation's RMSE and the tracker's estimate / raw;
  - in flight (every field of a 7-field window in flight): the truth's
    roughness, its RMS distance from a centred quadratic over 7 fields
    (a ball in free flight is smooth to micrometres there; a surface marker
    that circles a spinning ball's centre is not; in the paddle renders a
    flight runs through its impacts, which show here as roughness);
  - in flight: estimate / raw of causal least-squares quadratics over the
    last N fields of the raw points (N = 4 ... 20), the tracker's on the
    same fields beside it.
"""
import collections
import csv
import math
import sys

import numpy as np


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    d, tag = sys.argv[1], sys.argv[2]
    truth = collections.defaultdict(dict)  # ms -> ball -> (p, in_flight)
    with open(f"{d}/truth_1khz.csv") as f:
        for r in csv.DictReader(f):
            flying = r.get("in_flight")
            truth[round(float(r["t_s"]) * 1000)][int(r["ball_id"])] = (
                np.array([float(r[k]) for k in ("x_m", "y_m", "z_m")]),
                int(flying) if flying not in (None, "") else -1)
    tracks = collections.defaultdict(list)  # track -> [(t, raw, estimate, truth, in_flight)]
    with open(f"{d}/{tag}.points.csv") as f:
        for r in csv.DictReader(f):
            if r.get("confirmed", "1") != "1" or r["raw_x_m"] in ("", "nan"):
                continue
            t = float(r["t_s"])
            k0 = int(math.floor(t * 1000))
            frac = t * 1000 - k0
            if k0 not in truth or k0 + 1 not in truth:
                continue
            raw = np.array([float(r[k]) for k in ("raw_x_m", "raw_y_m", "raw_z_m")])
            est = np.array([float(r[k]) for k in ("x_m", "y_m", "z_m")])
            ball = min(truth[k0], key=lambda b: np.linalg.norm(truth[k0][b][0] - raw))
            if ball not in truth[k0 + 1]:
                continue
            q = truth[k0][ball][0] * (1 - frac) + truth[k0 + 1][ball][0] * frac
            if np.linalg.norm(raw - q) > 0.05:
                continue
            tracks[r["track_id"]].append((t, raw, est, q, truth[k0][ball][1]))

    pts = [p for tr in tracks.values() for p in tr]
    if not pts:
        sys.exit("no confirmed track point with a raw triangulation near a true ball")
    raw_sq = sum(np.sum((p[1] - p[3]) ** 2) for p in pts)
    est_sq = sum(np.sum((p[2] - p[3]) ** 2) for p in pts)
    print(f"{len(pts)} fields: raw RMSE {1000 * math.sqrt(raw_sq / len(pts)):.3f} mm, "
          f"estimate / raw {math.sqrt(est_sq / raw_sq):.3f}")

    def flying_windows(n, centred):
        for tr in tracks.values():
            for k in range(len(tr)):
                lo, hi = (k - n // 2, k + n // 2 + 1) if centred else (k - n + 1, k + 1)
                if lo < 0 or hi > len(tr):
                    continue
                seg = tr[lo:hi]
                if any(s[4] != 1 for s in seg) or seg[-1][0] - seg[0][0] > 0.02 * n:
                    continue
                yield tr[k], seg

    rough = []
    for p, seg in flying_windows(7, centred=True):
        ts = np.array([s[0] for s in seg]) - p[0]
        c, *_ = np.linalg.lstsq(np.vander(ts, 3), np.array([s[3] for s in seg]), rcond=None)
        rough.append(np.linalg.norm(p[3] - c[-1]))
    if not rough:
        print("in flight: no 7-field window (no in_flight column, or no flight seen that long)")
        return
    rough = 1000 * np.array(rough)
    print(f"in flight: truth off a centred quadratic over 7 fields: RMS {math.sqrt(np.mean(rough ** 2)):.3f} mm, "
          f"median {np.median(rough):.3f}, p95 {np.percentile(rough, 95):.3f} ({len(rough)} fields)")
    for n in (4, 6, 8, 10, 14, 20):
        fit_sq = raw = est = 0.0
        m = 0
        for p, seg in flying_windows(n, centred=False):
            ts = np.array([s[0] for s in seg]) - p[0]
            c, *_ = np.linalg.lstsq(np.vander(ts, 3), np.array([s[1] for s in seg]), rcond=None)
            fit_sq += np.sum((c[-1] - p[3]) ** 2)
            raw += np.sum((p[1] - p[3]) ** 2)
            est += np.sum((p[2] - p[3]) ** 2)
            m += 1
        if m:
            print(f"in flight: causal quadratic over {n:2d} fields: {math.sqrt(fit_sq / raw):.3f} of raw "
                  f"(tracker {math.sqrt(est / raw):.3f} on the same {m} fields)")


if __name__ == "__main__":
    main()
