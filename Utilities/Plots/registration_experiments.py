#!/usr/bin/python3
"""Plots of the registration experiments (`mtfn experiment angles|sid|movement|capture-range|
deepfluoro --csv FILE`) as PNG, from the CSV rows (one per case and method).

    /usr/bin/python3 Utilities/Plots/registration_experiments.py OUTDIR FILE.csv [FILE.csv ...]

Writes, for the experiments present in the CSVs:
  registration_angles.png         mPD against LAO-RAO and CRA-CAU angle per method (paper Fig. 6 A/B)
  registration_sid.png            mPD against SID per method
  registration_capture_range.png  success rate and mPD against the initial error (start mTRE) per method
  registration_movement.png       the movements on the table, success (o) or failure (x) of 'ours'
  registration_deepfluoro.png     mPD / mRPD / mTRE distributions (paper Table IV)
Needs matplotlib (Debian python3-matplotlib); it is not a build or CI dependency.
"""
import csv
import math
import os
import sys
from collections import defaultdict

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

COLOURS = {"ours": "tab:blue", "naive": "tab:orange", "pose-only": "tab:green"}
SUCCESS_MM = 5.0


def read_rows(paths):
    rows = []
    for p in paths:
        with open(p, newline="") as f:
            for r in csv.DictReader(f):
                if r.get("method") and r.get("key"):
                    rows.append(r)
    return rows


def fnum(r, k):
    v = r.get(k, "")
    return float(v) if v not in ("", None) else math.nan


def by(rows, key):
    d = defaultdict(list)
    for r in rows:
        d[key(r)].append(r)
    return d


def mpd_against(ax, rows, xkey, xlabel, title):
    """Mean mPD (+- sd over the cases at each x) per method; failures (mPD >= 5 mm) shown too,
    on a log axis, so the naive method's misses are visible next to sub-mm results."""
    for method, rs in sorted(by(rows, lambda r: r["method"]).items()):
        pts = by(rs, lambda r: fnum(r, xkey))
        xs = sorted(x for x in pts if not math.isnan(x))
        means, sds, rates = [], [], []
        for x in xs:
            v = [fnum(r, "mPD_mm") for r in pts[x] if not math.isnan(fnum(r, "mPD_mm"))]
            m = sum(v) / len(v) if v else math.nan
            means.append(m)
            sds.append(math.sqrt(sum((a - m) ** 2 for a in v) / (len(v) - 1)) if len(v) > 1 else 0)
            rates.append(sum(1 for r in pts[x] if r["success"] == "1") / len(pts[x]))
        ax.errorbar(xs, means, yerr=sds, marker="o", capsize=3, label=method, color=COLOURS.get(method))
    ax.axhline(SUCCESS_MM, color="grey", ls="--", lw=1)
    ax.set_yscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("mPD (mm, detector plane)")
    ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()


def save(fig, out, name):
    fig.tight_layout()
    path = os.path.join(out, name)
    fig.savefig(path, dpi=110)
    return path


def plot_angles(rows, out):
    lr = [r for r in rows if r["experiment"] == "lao-rao"]
    cc = [r for r in rows if r["experiment"] == "cra-cau"]
    if not lr and not cc:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    if lr:
        mpd_against(axes[0], lr, "primary_deg", "primary angle (deg, LAO > 0)", "(A) LAO-RAO")
    if cc:
        mpd_against(axes[1], cc, "secondary_deg", "secondary angle (deg, CRA > 0)", "(B) CRA-CAU")
    return save(fig, out, "registration_angles.png")


def plot_sid(rows, out):
    rs = [r for r in rows if r["experiment"] == "sid"]
    if not rs:
        return None
    fig, ax = plt.subplots(figsize=(6, 4.2))
    mpd_against(ax, rs, "sid_mm", "SID (mm)", "SID sweep (AP)")
    return save(fig, out, "registration_sid.png")


def plot_capture(rows, out):
    rs = [r for r in rows if r["experiment"] == "capture-range" and not math.isnan(fnum(r, "start_mTRE_mm"))]
    if not rs:
        return None
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for method, mr in sorted(by(rs, lambda r: r["method"]).items()):
        levels = by(mr, lambda r: (fnum(r, "init_error_mm"), fnum(r, "init_error_deg")))
        keys = sorted(levels)
        x = [sum(fnum(r, "start_mTRE_mm") for r in levels[k]) / len(levels[k]) for k in keys]
        sr = [100 * sum(1 for r in levels[k] if r["success"] == "1") / len(levels[k]) for k in keys]
        axes[0].plot(x, sr, marker="o", label=method, color=COLOURS.get(method))
        for k, xx, yy in zip(keys, x, sr):
            axes[0].annotate("%g mm/%g°" % k, (xx, yy), fontsize=7, textcoords="offset points", xytext=(0, 6),
                             ha="center")
        axes[1].scatter([fnum(r, "start_mTRE_mm") for r in mr], [fnum(r, "mPD_mm") for r in mr], s=14, label=method,
                        color=COLOURS.get(method))
    axes[0].set_xlabel("initial error: mean start mTRE (mm)")
    axes[0].set_ylabel("success rate (%, mPD < 5 mm)")
    axes[0].set_ylim(-5, 105)
    axes[0].set_title("capture range: success")
    axes[0].grid(True, alpha=0.3)
    axes[0].legend()
    axes[1].axhline(SUCCESS_MM, color="grey", ls="--", lw=1)
    axes[1].set_yscale("log")
    axes[1].set_xlabel("initial error: start mTRE (mm)")
    axes[1].set_ylabel("final mPD (mm)")
    axes[1].set_title("capture range: accuracy")
    axes[1].grid(True, which="both", alpha=0.3)
    axes[1].legend()
    return save(fig, out, "registration_capture_range.png")


def plot_movement(rows, out):
    rs = [r for r in rows if r["experiment"] == "movement"]
    if not rs:
        return None
    methods = sorted(set(r["method"] for r in rs))
    fig, axes = plt.subplots(1, len(methods), figsize=(4.6 * len(methods), 4.4), squeeze=False)
    for ax, method in zip(axes[0], methods):
        mr = [r for r in rs if r["method"] == method]
        for ok, mk in (("1", "o"), ("0", "x")):
            sel = [r for r in mr if r["success"] == ok]
            ax.scatter([fnum(r, "shift_x_mm") for r in sel], [fnum(r, "shift_z_mm") for r in sel], marker=mk,
                       color="tab:blue" if ok == "1" else "tab:red", label="success" if ok == "1" else "failure")
        ax.set_xlabel("shift left-right (mm)")
        ax.set_ylabel("shift head-feet (mm)")
        n = len(mr)
        ax.set_title("%s: %d/%d successful" % (method, sum(1 for r in mr if r["success"] == "1"), n))
        ax.set_aspect("equal")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    return save(fig, out, "registration_movement.png")


def plot_deepfluoro(rows, out):
    rs = [r for r in rows if r["experiment"] == "deepfluoro" and r["method"] == "ours"]
    if not rs:
        return None
    fig, ax = plt.subplots(figsize=(6, 4.2))
    data = [[fnum(r, k) for r in rs if not math.isnan(fnum(r, k))] for k in ("mPD_mm", "mRPD_mm", "mTRE_mm")]
    ax.boxplot(data, labels=["mPD", "mRPD", "mTRE"])
    ax.set_ylabel("mm")
    ax.set_title("DeepFluoro-style, ours (%d images)" % len(rs))
    ax.grid(True, alpha=0.3)
    return save(fig, out, "registration_deepfluoro.png")


def main(argv):
    if len(argv) < 3:
        print(__doc__, file=sys.stderr)
        return 1
    out = argv[1]
    os.makedirs(out, exist_ok=True)
    rows = read_rows(argv[2:])
    if not rows:
        print("no rows in " + ", ".join(argv[2:]), file=sys.stderr)
        return 2
    for f in (plot_angles, plot_sid, plot_capture, plot_movement, plot_deepfluoro):
        p = f(rows, out)
        if p:
            print("wrote " + p)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
