#!/usr/bin/env python3
"""How well simple causal filters that know every catch and throw can do in
the hands, on a tracked juggling render.

Usage: stereo_hand_filters.py DIR POINTS.csv [--raw-sigma M]

DIR is a `vigil sim juggle` render (truth_1khz.csv: the phases are the
truth's in_flight column), POINTS.csv the `vigil stereo --points` file of a
run on it. The raw triangulations of each ball (points paired with the
nearest true ball within 50 mm, stereo_points.py) are filtered again,
causally, by a family of Kalman filters told each field's true phase: in
flight gravity exactly (0.003 m/s^2 of unmodelled acceleration, the
tracker's quiet flight); in a hand either a random-acceleration model (white acceleration q) or a
constant-acceleration one (white jerk q, the acceleration unknown at each
catch), for a range of q. The table gives each filter's estimate / raw RMSE
in flight, in the hands and overall: the hands' best over the family says
how far below the raw triangulation a hand's motion can be averaged at the
field rate without a model of the hand. It also prints the quartiles of the
tracker's own held_p in flight and in the hands. (docs/results.md,
"Juggling sensor".)
"""
import argparse
import collections

import numpy as np

from stereo_points import paired_points


def paired_history(points):
    """Each ball's raw points with the truth, in time order (points of an
    unknown phase left out: the filters are told the phase)."""
    hist = collections.defaultdict(list)
    for p in points:
        if p.in_flight in (0, 1):
            hist[p.ball].append((p.t, p.raw, p.truth, p.in_flight))
    for h in hist.values():
        h.sort(key=lambda x: x[0])
    return hist


def white_noise_q(order, q, dt):
    """Process noise of a white (order=1: acceleration, 2: jerk) input on
    [p, v, a] per axis, as 3x3 blocks."""
    if order == 1:
        b = np.array([[dt**3 / 3, dt**2 / 2, 0], [dt**2 / 2, dt, 0], [0, 0, 0]])
    else:
        b = np.array([[dt**5 / 20, dt**4 / 8, dt**3 / 6], [dt**4 / 8, dt**3 / 3, dt**2 / 2],
                      [dt**3 / 6, dt**2 / 2, dt]])
    return np.kron(b, np.eye(3)) * q * q


def run(hist, hand_model, q, raw_sigma):
    R = np.eye(3) * raw_sigma**2
    H = np.hstack([np.eye(3), np.zeros((3, 6))])
    sq = {0: [0.0, 0.0], 1: [0.0, 0.0]}  # phase -> [estimate, raw] squared error sums
    for h in hist.values():
        x = None
        for (t, raw, p, flying) in h:
            if x is None or t - t_last > 0.1:  # a fresh start after a gap
                x = np.concatenate([raw, np.zeros(6)])
                P = np.diag([raw_sigma**2] * 3 + [16.0] * 3 + [400.0] * 3)
            else:
                dt = t - t_last
                F = np.eye(9)
                F[:3, 3:6] = np.eye(3) * dt
                F[:3, 6:9] = np.eye(3) * dt * dt / 2
                F[3:6, 6:9] = np.eye(3) * dt
                if flying:
                    x[6:9] = [0.0, 0.0, -9.81]
                    P[6:9, :] = 0.0
                    P[:, 6:9] = 0.0
                    Q = white_noise_q(1, 0.003, dt)
                    if not was_flying:
                        P[3:6, 3:6] += np.eye(3) * 0.25  # the release
                elif hand_model == "random acceleration":
                    x[6:9] = 0.0
                    P[6:9, :] = 0.0
                    P[:, 6:9] = 0.0
                    Q = white_noise_q(1, q, dt)
                    if was_flying:
                        P[3:6, 3:6] += np.eye(3)  # the catch
                else:
                    if was_flying:
                        P[6:9, 6:9] = np.eye(3) * 400.0  # the hand's acceleration is unknown at the catch
                    Q = white_noise_q(2, q, dt)
                x = F @ x
                P = F @ P @ F.T + Q
            t_last = t
            S = H @ P @ H.T + R
            K = P @ H.T @ np.linalg.inv(S)
            x = x + K @ (raw - H @ x)
            P = (np.eye(9) - K @ H) @ P
            was_flying = flying
            sq[flying][0] += np.sum((x[:3] - p) ** 2)
            sq[flying][1] += np.sum((raw - p) ** 2)
    ratio = lambda a, b: np.sqrt(a / b) if b > 0 else float("nan")
    return (ratio(*sq[1]), ratio(*sq[0]), ratio(sq[0][0] + sq[1][0], sq[0][1] + sq[1][1]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("render")
    ap.add_argument("points")
    ap.add_argument("--raw-sigma", type=float, default=0.001, help="the filters' raw noise, m (1-sigma per axis)")
    a = ap.parse_args()
    points = paired_points(a.render, a.points)
    hist = paired_history(points)
    if not hist:
        raise SystemExit("no track point with a raw triangulation near a true ball of known phase")
    held = collections.defaultdict(list)
    for p in points:
        held[p.in_flight].append(p.held_p)
    for phase, name in ((1, "in flight"), (0, "in a hand")):
        if held[phase] and not np.isnan(held[phase]).all():
            q = np.nanpercentile(held[phase], [25, 50, 75])
            print(f"the tracker's held_p {name}: quartiles {q[0]:.3f} {q[1]:.3f} {q[2]:.3f} ({len(held[phase])} fields)")
    print(f"{sum(len(h) for h in hist.values())} fields with a raw point; estimate / raw RMSE:")
    print(f"{'hand model':22s} {'q':>6s} {'flight':>7s} {'hand':>7s} {'all':>7s}")
    for model, unit, qs in (("random acceleration", "m/s^2", (1, 3, 10, 30, 100)),
                            ("constant acceleration", "m/s^3", (3, 10, 30, 100, 300, 1000))):
        for q in qs:
            f, h, al = run(hist, model, q, a.raw_sigma)
            print(f"{model:22s} {q:6g} {f:7.3f} {h:7.3f} {al:7.3f}   (q in {unit})")


if __name__ == "__main__":
    main()
