"""The tracked points of a juggling run paired with the render's truth, for
the scripts that score them (stereo_local_fits.py, stereo_hand_filters.py).

paired_points(DIR, POINTS.csv) reads `vigil sim juggle`'s DIR/truth_1khz.csv
and a `vigil stereo --points` file, and returns one record per confirmed
track point with a raw triangulation: the true ball nearest to the raw
point (within gate_m), the truth interpolated to the field's time, and its
phase (in_flight: 1 flying, 0 in a hand, -1 unknown).
"""
import collections
import csv
import math

import numpy as np

Point = collections.namedtuple("Point", "track t raw estimate truth in_flight ball held_p")


def paired_points(render_dir, points_path, gate_m=0.05):
    truth = collections.defaultdict(dict)  # ms -> ball -> (p, in_flight)
    with open(f"{render_dir}/truth_1khz.csv") as f:
        for r in csv.DictReader(f):
            flying = r.get("in_flight")
            truth[round(float(r["t_s"]) * 1000)][int(r["ball_id"])] = (
                np.array([float(r[k]) for k in ("x_m", "y_m", "z_m")]),
                int(flying) if flying not in (None, "") else -1)
    out = []
    with open(points_path) as f:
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
            if np.linalg.norm(raw - q) > gate_m:
                continue
            held = float(r["held_p"]) if r.get("held_p") not in (None, "") else float("nan")
            out.append(Point(r["track_id"], t, raw, est, q, truth[k0][ball][1], ball, held))
    return out
