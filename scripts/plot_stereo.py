#!/usr/bin/python3
"""Figures of the juggling sensor, after the paper's figures 3 to 5.

Height through a flight out of view (figure 3): the truth, the 1 kHz output
(prediction while nothing is measured) and the raw triangulations, with the
fields in which the ball was not measured shaded.

    /usr/bin/python3 scripts/plot_stereo.py height --tracks TRACKS.csv \
        --points POINTS.csv --truth DIR/truth_1khz.csv [--ball-track 1] \
        [--from 2.0 --to 4.0] --out height.png

Image-plane tracks and windows through an occlusion (figures 4 and 5): every
window of one camera over a time span, coloured by track, with its verdict,
and the centroids measured.

    /usr/bin/python3 scripts/plot_stereo.py windows --windows WINDOWS.csv \
        --camera 0 --from 1.0 --to 1.6 --out windows.png [--width 1280 --height 1024]
"""
import argparse
import csv
import math
import sys

import find_matplotlib  # noqa: F401  (re-runs under Debian's python3 when this one lacks matplotlib)
import matplotlib

matplotlib.use("Agg")
import matplotlib.patches as patches  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown"]


def rows(path):
    with open(path, newline="") as f:
        yield from csv.DictReader(f)


def num(text):
    return float(text) if text not in ("", None) else math.nan


def shaded_spans(points):
    """(start, end) of runs of fields in which the track was not measured."""
    spans, start = [], None
    for p in points:
        if p[1] == 0 and start is None:
            start = p[0]
        elif p[1] > 0 and start is not None:
            spans.append((start, p[0]))
            start = None
    if start is not None:
        spans.append((start, points[-1][0]))
    return spans


def height(args):
    truth = {}
    for r in rows(args.truth):
        truth.setdefault(int(float(r["ball_id"])), []).append((float(r["t_s"]), float(r["z_m"]),
                                                               float(r["x_m"]), float(r["y_m"])))
    out = {}
    for r in rows(args.tracks):
        out.setdefault(int(r["ball_id"]), []).append((float(r["t_s"]), float(r["z_m"]), float(r["x_m"]),
                                                      float(r["y_m"])))
    pts = {}
    for r in rows(args.points):
        pts.setdefault(int(r["track_id"]), []).append(
            (float(r["t_s"]), int(r["cameras"]), num(r["raw_z_m"]), float(r["pred_z_m"])))
    lo = args.t_from if args.t_from is not None else -math.inf
    hi = args.t_to if args.t_to is not None else math.inf
    track = args.ball_track if args.ball_track is not None else min(out) if out else None
    if track is None or track not in out:
        sys.exit(f"plot_stereo: no output track {track} in {args.tracks}")
    # The true ball this track follows: the nearest at its first output.
    t0, z0, x0, y0 = next(p for p in out[track] if lo <= p[0] <= hi)
    def dist(ball):
        near = min(truth[ball], key=lambda p: abs(p[0] - t0))
        return math.dist((near[1], near[2], near[3]), (z0, x0, y0))
    ball = min(truth, key=dist)

    fig, (ax, ax_err) = plt.subplots(2, 1, figsize=(9, 6.5), sharex=True,
                                     gridspec_kw={"height_ratios": [2.2, 1]})
    tt = [p for p in truth[ball] if lo <= p[0] <= hi]
    ax.plot([p[0] for p in tt], [p[1] for p in tt], color="black", lw=1.0, label="truth")
    oo = [p for p in out[track] if lo <= p[0] <= hi]
    ax.plot([p[0] for p in oo], [p[1] for p in oo], color="tab:blue", lw=1.0, ls="--",
            label="vigil 1 kHz output")
    pp = [p for p in pts.get(track, []) if lo <= p[0] <= hi]
    raw = [p for p in pp if not math.isnan(p[2])]
    ax.plot([p[0] for p in raw], [p[2] for p in raw], ".", color="tab:red", ms=4,
            label="raw triangulation (fields)")
    # Shade runs of fields without a measurement (out of view or occluded).
    for a, b in shaded_spans(pp):
        ax.axvspan(a, b, color="0.85", lw=0)
    for a, b in shaded_spans(pp):
        ax_err.axvspan(a, b, color="0.85", lw=0)
    # 3D error of the output against the truth at the same instant (ms grid).
    truth_at = {round(p[0], 4): p for p in truth[ball]}
    err = [(p[0], 1e3 * math.dist((p[1], p[2], p[3]), (truth_at[round(p[0], 4)][1:])))
           for p in oo if round(p[0], 4) in truth_at]
    ax_err.plot([e[0] for e in err], [e[1] for e in err], color="tab:blue", lw=0.8)
    ax_err.set_ylabel("3D error, mm")
    ax_err.set_xlabel("time, s")
    ax_err.grid(alpha=0.3)
    ax.set_ylabel("height z, m")
    ax.set_title(args.title or "Height through flights out of view (shaded: no measurement)")
    ax.legend(loc="upper right", fontsize=8)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)


def windows(args):
    fig, ax = plt.subplots(figsize=(8, 6.4))
    lo = args.t_from if args.t_from is not None else -math.inf
    hi = args.t_to if args.t_to is not None else math.inf
    seen_tracks = {}
    extent = [math.inf, math.inf, -math.inf, -math.inf]
    marks = {"valid": "o", "not_a_ball": "x", "truncated": "^", "empty": "s"}
    for r in rows(args.windows):
        t = float(r["t_s"])
        if int(r["camera"]) != args.camera or not (lo <= t <= hi):
            continue
        track = int(r["track_id"])
        colour = COLOURS[(track - 1) % len(COLOURS)]
        x0, y0, x1, y1 = (int(r[k]) for k in ("x0", "y0", "x1", "y1"))
        if x1 > x0 and y1 > y0:
            extent = [min(extent[0], x0), min(extent[1], y0), max(extent[2], x1), max(extent[3], y1)]
            ax.add_patch(patches.Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, lw=0.6,
                                           ec=colour, alpha=0.6))
        verdict = r["verdict"]
        if verdict == "valid":
            ax.plot(float(r["u_px"]), float(r["v_px"]), marks["valid"], color=colour, ms=3)
        else:
            ax.plot(float(r["pred_u_px"]), float(r["pred_v_px"]), marks.get(verdict, "+"), color=colour,
                    ms=5, mfc="none")
        seen_tracks[track] = colour
    for track, colour in sorted(seen_tracks.items()):
        ax.plot([], [], "s", color=colour, mfc="none", label=f"track {track}: windows")
    ax.plot([], [], "o", color="0.3", ms=3, label="centroid (valid)")
    ax.plot([], [], "x", color="0.3", label="not a ball (merged): prediction")
    ax.plot([], [], "^", color="0.3", mfc="none", label="truncated: prediction")
    if args.full or not math.isfinite(extent[0]):
        ax.set_xlim(0, args.width)
        ax.set_ylim(args.height, 0)  # image rows grow downwards
    else:  # zoom on the windows
        ax.set_xlim(max(0, extent[0] - 40), min(args.width, extent[2] + 40))
        ax.set_ylim(min(args.height, extent[3] + 40), max(0, extent[1] - 40))
    ax.set_aspect("equal")
    ax.set_xlabel("u, px")
    ax.set_ylabel("v, px")
    ax.set_title(args.title or f"Camera {args.camera}: windows and centroids, t = {lo:g} to {hi:g} s")
    ax.legend(loc="lower right", fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out, dpi=130)


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="figure", required=True)
    h = sub.add_parser("height")
    h.add_argument("--tracks", required=True)
    h.add_argument("--points", required=True)
    h.add_argument("--truth", required=True)
    h.add_argument("--ball-track", type=int)
    w = sub.add_parser("windows")
    w.add_argument("--windows", required=True)
    w.add_argument("--camera", type=int, default=0)
    w.add_argument("--width", type=int, default=1280)
    w.add_argument("--height", type=int, default=1024)
    w.add_argument("--full", action="store_true", help="the whole image, not the windows' extent")
    for s in (h, w):
        s.add_argument("--from", dest="t_from", type=float)
        s.add_argument("--to", dest="t_to", type=float)
        s.add_argument("--title")
        s.add_argument("--out", required=True)
    args = p.parse_args()
    height(args) if args.figure == "height" else windows(args)


if __name__ == "__main__":
    main()
