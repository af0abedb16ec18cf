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
import math
import sys

import numpy as np

from stereo_points import paired_points


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    d, tag = sys.argv[1], sys.argv[2]
    tracks = collections.defaultdict(list)  # track -> [(t, raw, estimate, truth, in_flight)]
    for p in paired_points(d, f"{d}/{tag}.points.csv"):
        tracks[p.track].append((p.t, p.raw, p.estimate, p.truth, p.in_flight))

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
