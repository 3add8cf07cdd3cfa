#!/usr/bin/env python3
"""Our tracker against OpenCV's cv2.HoughCircles on the very same rendered frames.

Input: a directory written by
    cargo run --release -p catchbench-bench --example tracker_dataset -- \
        --scene scenes/paper-device-a.toml --throws N --out DIR
(truth.csv, ours*.csv, the PNG frames). Run through tools/hough-compare, which keeps
OpenCV in a venv under target/hough-venv (benchmark only, never a Rust dependency).

What it does:
- splits the throws into a tuning subset (every --tune-stride-th frame of the first
  --tune-throws throws) and an
  evaluation subset (the rest); both trackers are scored on the evaluation subset only;
- for HOUGH_GRADIENT and HOUGH_GRADIENT_ALT, on the raw frame and on the background
  difference |I - B|, with and without a Gaussian pre-blur, grid-searches HoughCircles'
  parameters on the tuning subset, with minRadius/maxRadius from the same radius hint
  our tracker gets (hint_radius_px in truth.csv, times 1 -/+ a tolerance that is also
  tuned); the objective is (share of in-view frames whose strongest circle lies within
  2 px of the truth) - (share of no-ball frames with any circle), ties broken by the
  smaller median error;
- times each tuned variant per frame on one thread (cv2.setNumThreads(1)), the fastest
  of --reps runs per frame, preprocessing (difference, blur) included, PNG decoding
  excluded (as for ours, whose ms column is the fastest of the example's --reps runs of
  Tracker::detect);
- writes the comparison table (Markdown) to DIR/hough-compare.md and prints it.
"""

import argparse
import csv
import itertools
import json
import math
import os
import sys
import time

import cv2
import numpy as np

HIT_PX = 2.0


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def fnum(s):
    return float(s) if s not in ("", None) else None


def load_dataset(d):
    truth = read_csv(os.path.join(d, "truth.csv"))
    rows = []
    for r in truth:
        u, v = fnum(r["u_px"]), fnum(r["v_px"])
        rows.append(
            {
                "file": r["file"],
                "throw": int(r["throw"]),
                "in_view": r["in_view"] == "true",
                "truth": (u, v) if u is not None else None,
                "background": r["background"],
                "hint_r": float(r["hint_radius_px"]),
            }
        )
    ours = {}
    for name in sorted(os.listdir(d)):
        if name.startswith("ours") and name.endswith(".csv"):
            mode = name[:-4]
            mode = "ours" if mode == "ours" else mode[len("ours-"):]
            ours[mode] = {
                r["file"]: {
                    "uv": (float(r["u_px"]), float(r["v_px"]))
                    if r["detected"] == "true"
                    else None,
                    "ms": float(r["ms"]),
                }
                for r in read_csv(os.path.join(d, name))
            }
    return rows, ours


class Images:
    def __init__(self, d):
        self.d = d
        self.cache = {}

    def get(self, name):
        img = self.cache.get(name)
        if img is None:
            path = os.path.join(self.d, name)
            img = cv2.imread(path, cv2.IMREAD_GRAYSCALE)
            if img is None:
                sys.exit(f"hough-compare: cannot read {path}")
            self.cache[name] = img
        return img


def prepare(frame, bg, cfg):
    img = cv2.absdiff(frame, bg) if cfg["input"] == "diff" else frame
    if cfg["blur"] > 0:
        img = cv2.GaussianBlur(img, (0, 0), cfg["blur"])
    return img


def hough(img, r_hint, cfg):
    rmin = max(1, int(math.floor(r_hint * (1.0 - cfg["tol"]))))
    rmax = int(math.ceil(r_hint * (1.0 + cfg["tol"])))
    c = cv2.HoughCircles(
        img,
        cfg["method_id"],
        cfg["dp"],
        max(4.0 * r_hint, 1.0),
        param1=cfg["param1"],
        param2=cfg["param2"],
        minRadius=rmin,
        maxRadius=rmax,
    )
    if c is None or len(c) == 0 or len(c[0]) == 0:
        return None
    x, y, _r = c[0][0]
    return (float(x), float(y))


def grid():
    for inp, blur, tol in itertools.product(["raw", "diff"], [0.0, 1.5], [0.1, 0.2]):
        for p1, p2 in itertools.product([50, 100, 200], [8, 12, 18, 25]):
            yield {
                "method": "HOUGH_GRADIENT",
                "method_id": cv2.HOUGH_GRADIENT,
                "dp": 1.0,
                "param1": p1,
                "param2": p2,
                "input": inp,
                "blur": blur,
                "tol": tol,
            }
        for p1, p2 in itertools.product([100, 300], [0.5, 0.7, 0.85]):
            yield {
                "method": "HOUGH_GRADIENT_ALT",
                "method_id": cv2.HOUGH_GRADIENT_ALT,
                "dp": 1.5,
                "param1": p1,
                "param2": p2,
                "input": inp,
                "blur": blur,
                "tol": tol,
            }


def score(rows, answers):
    """Statistics of one tracker's answers (a dict file -> (u, v) or None)."""
    errs, in_view, det, no_ball, false_det, hits = [], 0, 0, 0, 0, 0
    for r in rows:
        a = answers.get(r["file"])
        if r["truth"] is None:
            no_ball += 1
            false_det += a is not None
        elif r["in_view"]:
            in_view += 1
            if a is not None:
                det += 1
                e = math.hypot(a[0] - r["truth"][0], a[1] - r["truth"][1])
                errs.append(e)
                hits += e <= HIT_PX
    errs.sort()
    q = lambda p: errs[max(0, math.ceil(p * len(errs)) - 1)] if errs else float("nan")
    return {
        "in_view": in_view,
        "detected": det,
        "hits": hits,
        "no_ball": no_ball,
        "false": false_det,
        "rms": math.sqrt(sum(e * e for e in errs) / len(errs)) if errs else float("nan"),
        "median": q(0.5),
        "p95": q(0.95),
        "max": errs[-1] if errs else float("nan"),
    }


def objective(s):
    hit_rate = s["hits"] / max(1, s["in_view"])
    false_rate = s["false"] / max(1, s["no_ball"])
    med = s["median"] if not math.isnan(s["median"]) else 1e9
    return (hit_rate - false_rate, -med)


def run_cfg(rows, imgs, cfg, reps=0):
    out, ms = {}, []
    for r in rows:
        frame, bg = imgs.get(r["file"]), imgs.get(r["background"])
        best = float("inf")
        for _ in range(max(1, reps)):
            t0 = time.perf_counter()
            res = hough(prepare(frame, bg, cfg), r["hint_r"], cfg)
            best = min(best, (time.perf_counter() - t0) * 1e3)
        out[r["file"]] = res
        ms.append(best)
    return out, (sum(ms) / len(ms) if ms else float("nan"))


def label(cfg):
    return (
        f"{cfg['method']} on {'|I-B|' if cfg['input'] == 'diff' else 'raw frame'}"
        f"{', blur 1.5' if cfg['blur'] else ''}"
    )


def params_text(cfg):
    return (
        f"dp {cfg['dp']}, param1 {cfg['param1']}, param2 {cfg['param2']}, "
        f"radius {1 - cfg['tol']:.2f}-{1 + cfg['tol']:.2f} x hint"
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dir")
    ap.add_argument("--tune-throws", type=int, default=2)
    ap.add_argument("--tune-stride", type=int, default=2,
                    help="tune on every k-th frame of the tuning throws")
    ap.add_argument("--reps", type=int, default=3)
    ap.add_argument("--out", default=None)
    ap.add_argument("--tuned", default=None,
                    help="take the tuned configurations from this hough-best.json "
                         "(of an earlier run) instead of tuning; all throws are evaluated")
    a = ap.parse_args()
    cv2.setNumThreads(1)
    rows, ours = load_dataset(a.dir)
    if "ours" not in ours:
        sys.exit(f"hough-compare: no ours.csv in {a.dir}")
    throws = sorted({r["throw"] for r in rows})
    tune_set = set() if a.tuned else set(throws[: a.tune_throws])
    tune = [r for r in rows if r["throw"] in tune_set][:: max(1, a.tune_stride)]
    evals = [r for r in rows if r["throw"] not in tune_set]
    if not evals:
        sys.exit("hough-compare: no throws left for evaluation; lower --tune-throws")
    imgs = Images(a.dir)

    # Tuning: best configuration per (method, input).
    best = {}
    t0 = time.time()
    n = 0
    if a.tuned:
        with open(a.tuned) as f:
            for cfg in json.load(f).values():
                cfg["method_id"] = getattr(cv2, cfg["method"])
                best[(cfg["method"], cfg["input"])] = (None, cfg, None)
    for cfg in [] if a.tuned else grid():
        key = (cfg["method"], cfg["input"])
        ans, _ = run_cfg(tune, imgs, cfg)
        s = score(tune, ans)
        o = objective(s)
        n += 1
        if key not in best or o > best[key][0]:
            best[key] = (o, cfg, s)
    print(
        f"tuned {n} configurations on {len(tune)} frames of throws {sorted(tune_set)} "
        f"in {time.time() - t0:.0f} s",
        file=sys.stderr,
    )
    imgs.cache.clear()

    # Evaluation on the other throws.
    table = []
    for mode, ans in ours.items():
        s = score(evals, {f: v["uv"] for f, v in ans.items()})
        ms = [ans[r["file"]]["ms"] for r in evals if r["file"] in ans]
        s["ms"] = sum(ms) / len(ms) if ms else float("nan")
        table.append((f"ours: {mode}", "", s))
    for key in sorted(best):
        _o, cfg, _s = best[key]
        ans, ms = run_cfg(evals, imgs, cfg, reps=a.reps)
        s = score(evals, ans)
        s["ms"] = ms
        table.append((f"HoughCircles: {label(cfg)}", params_text(cfg), s))
    ours_ms = next(s["ms"] for name, _, s in table if name == "ours: ours")

    n_in = sum(r["in_view"] for r in evals)
    n_nb = sum(r["truth"] is None for r in evals)
    n_part = sum(r["truth"] is not None and not r["in_view"] for r in evals)
    lines = [
        f"Evaluation: {len(throws) - len(tune_set)} throws (seeds "
        f"{min(r['throw'] for r in evals)}-{max(r['throw'] for r in evals)}), "
        f"{len(evals)} frames: {n_in} with the ball fully in view, {n_nb} no-ball, "
        f"{n_part} partly out of view (not scored). HoughCircles "
        + (f"configurations from {a.tuned}" if a.tuned else
           f"tuned on {len(tune)} frames of {len(tune_set)} other throws")
        + ". One thread; ms = mean over "
        f"frames of the fastest of {a.reps} runs.",
        "",
        "| tracker | centre error RMS (px) | median (px) | p95 (px) | max (px) | "
        "detected (in view) | false detections (no ball) | ms/frame | time vs ours |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    for name, params, s in table:
        lines.append(
            f"| {name}{' (' + params + ')' if params else ''} | {s['rms']:.3f} | "
            f"{s['median']:.3f} | {s['p95']:.3f} | {s['max']:.2f} | "
            f"{s['detected']}/{s['in_view']} ({100 * s['detected'] / max(1, s['in_view']):.1f} %) | "
            f"{s['false']}/{s['no_ball']} | {s['ms']:.3f} | {s['ms'] / ours_ms:.1f}x |"
        )
    text = "\n".join(lines) + "\n"
    print(text)
    out = a.out or os.path.join(a.dir, "hough-compare.md")
    with open(out, "w") as f:
        f.write(text)
    if a.tuned:
        return
    with open(os.path.join(a.dir, "hough-best.json"), "w") as f:
        json.dump(
            {f"{k[0]} {k[1]}": {x: y for x, y in v[1].items() if x != "method_id"}
             for k, v in best.items()},
            f,
            indent=1,
        )


if __name__ == "__main__":
    main()
