#!/usr/bin/python3
"""matplotlib_figures.py -- the reference for bench/figures_bench.sh.

Draws the figures declared in RUN_DIR/scenario.ini ([figure.*] sections, the
same keys render/figures.c reads) from the same RUN_DIR/cases/CASE/
trajectory.csv files, with matplotlib (Debian's python3-matplotlib, Agg
backend), at the same page size and dpi (8 x 5 in at 200 dpi = 1600 x 1000 px
unless `size` says otherwise), into OUT_DIR/NAME.png and NAME.svg.

It does what a careful matplotlib user would do for the same figures: each CSV
is read once with numpy.loadtxt (only the needed columns), legends use
loc="best" (matplotlib's own curve avoidance), insets use Axes.inset_axes +
indicate_inset_zoom, the shift start is an axvline. Path simplification stays at
matplotlib's default (on).

usage: matplotlib_figures.py RUN_DIR [OUT_DIR]   (default OUT_DIR: RUN_DIR/figures_mpl)
"""
import configparser
import json
import os
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

DPI = 200
# Okabe-Ito colours and dash patterns, in the order render/plot.c uses them.
COLOURS = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"]
DASHES = ["-", "--", ":", "-.", (0, (8, 3)), (0, (6, 2, 1, 2, 1, 2))]
LOCS = {"auto": "best", "upper right": "upper right", "upper left": "upper left",
        "lower left": "lower left", "lower right": "lower right"}
# inset boxes in axes fractions, leaving room for the inset's tick labels
INSET_BOXES = {"upper left": [0.09, 0.50, 0.38, 0.44], "upper right": [0.58, 0.50, 0.38, 0.44],
               "lower left": [0.09, 0.10, 0.38, 0.40], "lower right": [0.58, 0.10, 0.38, 0.40]}

plt.rcParams.update({"font.family": "DejaVu Sans", "font.size": 12, "axes.titlesize": 14,
                     "axes.labelsize": 14, "legend.fontsize": 12, "svg.fonttype": "path"})


def markup(s):
    """Pango markup -> matplotlib text (subscripts and superscripts as mathtext)."""
    if s is None:
        return None
    s = re.sub(r"<sub>(.*?)</sub>", lambda m: r"$_{\mathrm{%s}}$" % m.group(1).replace(" ", r"\ "), s)
    s = re.sub(r"<sup>(.*?)</sup>", lambda m: r"$^{\mathrm{%s}}$" % m.group(1).replace(" ", r"\ "), s)
    s = re.sub(r"</?[a-z]+>", "", s)
    return s.replace("&amp;", "&").replace("&lt;", "<").replace("&gt;", ">")


def split_list(v):
    out, cur, q = [], "", False
    for ch in v:
        if ch == '"':
            q = not q
        elif ch == "," and not q:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    out.append(cur.strip())
    return out


def nums(v):
    return [float(x) for x in split_list(v)]


def least_data_corner(ax, lines):
    """The inset corner covering the fewest data points (as render/plot.c chooses)."""
    best, best_n = "upper left", None
    for loc, (x0, y0, w, h) in INSET_BOXES.items():
        n = 0
        for ln in lines:
            xy = ax.transLimits.transform(np.column_stack(ln.get_data()))
            n += int(np.count_nonzero((xy[:, 0] > x0 - 0.05) & (xy[:, 0] < x0 + w + 0.02) &
                                      (xy[:, 1] > y0 - 0.08) & (xy[:, 1] < y0 + h + 0.02)))
        if best_n is None or n < best_n:
            best, best_n = loc, n
    return best


def main():
    run = sys.argv[1]
    out = sys.argv[2] if len(sys.argv) > 2 else os.path.join(run, "figures_mpl")
    os.makedirs(out, exist_ok=True)
    cp = configparser.ConfigParser(interpolation=None, strict=False, inline_comment_prefixes=None)
    cp.optionxform = str
    cp.read(os.path.join(run, "scenario.ini"), encoding="utf-8")
    with open(os.path.join(run, "manifest.json"), encoding="utf-8") as fp:
        manifest = {c["id"]: c for c in json.load(fp)["cases"]}
    groups = {}
    for cid, c in manifest.items():
        groups.setdefault(c.get("group", ""), []).append(cid)
    t_shift = float(cp.get("shift", "start", fallback="10"))

    # which columns each case needs, so every CSV is read once
    figs = [s for s in cp.sections() if s.startswith("figure.")]
    specs = []
    need = {}
    for sec in figs:
        f = dict(cp.items(sec))
        rows, cols = (int(x) for x in f.get("panels", "1x1").lower().split("x"))
        panels = []
        for i in range(rows * cols):
            letter = chr(ord("a") + i)
            p = {k: v for k, v in f.items() if "." not in k}
            p.update({k[2:]: v for k, v in f.items() if k.startswith(letter + ".")})
            cases = []
            for c in split_list(p["cases"]):
                cases += [c] if c in manifest else groups.get(c, [])
            sigs = split_list(p["signals"])
            for c in cases:
                need.setdefault(c, {"time_s"}).update(sigs)
            p["_cases"], p["_sigs"] = cases, sigs
            panels.append(p)
        specs.append((sec[7:], f, rows, cols, panels))

    data = {}
    for c, cols in need.items():
        if manifest[c].get("status") != "ok":
            continue
        path = os.path.join(run, "cases", c, "trajectory.csv")
        with open(path, encoding="utf-8") as fp:
            header = fp.readline().strip().split(",")
        idx = [header.index(k) for k in sorted(cols) if k in header]
        arr = np.loadtxt(path, delimiter=",", skiprows=1, usecols=idx, ndmin=2)
        data[c] = {header[j]: arr[:, n] for n, j in enumerate(idx)}

    for name, f, rows, cols, panels in specs:
        w, h = (float(x) for x in f.get("size", "8x5").lower().split("x"))
        fig, axs = plt.subplots(rows, cols, figsize=(w, h), dpi=DPI, squeeze=False)
        for i, p in enumerate(panels):
            ax = axs[i // cols][i % cols]
            series = [(c, s) for c in p["_cases"] for s in p["_sigs"]]
            labels = split_list(p["labels"]) if "labels" in p else None
            if labels is None:
                labels = [None] if len(series) == 1 else (
                    [c for c, _ in series] if len(p["_sigs"]) == 1 else [s for _, s in series])
            lines = []
            for k, (c, s) in enumerate(series):
                d = data.get(c)
                lab = markup(labels[k])
                if d is None or s not in d:
                    ax.plot([], [], color="grey", label=(lab or c) + " (no data)")
                    continue
                lines.append(ax.plot(d["time_s"], d[s], color=COLOURS[k % 7],
                                     linestyle=DASHES[k % 6], lw=1.6, label=lab)[0])
            title = p.get("title") if (rows * cols > 1 or "title" in p) else None
            if title:
                ax.set_title(markup(title))
            ax.set_xlabel(markup(p.get("xlabel", "t (s)")))
            ax.set_ylabel(markup(p.get("ylabel", "")))
            if p.get("xlim", "auto") != "auto":
                ax.set_xlim(*nums(p["xlim"]))
            if p.get("ylim", "auto") != "auto":
                ax.set_ylim(*nums(p["ylim"]))
            if p.get("grid", "on") == "on":
                ax.grid(True, color="0.88", lw=0.8)
            ax.minorticks_on()
            if p.get("vline", "shift") == "shift":
                ax.axvline(t_shift, color="0.3", ls="--", lw=0.8)
                if rows * cols == 1:
                    ax.text(t_shift, 0.98, " shift start", transform=ax.get_xaxis_transform(),
                            va="top", fontsize=11, color="0.3")
            if "letter" in p or rows * cols > 1:
                letter = p.get("letter", "(%c)" % (ord("a") + i))
                if letter:
                    ax.text(-0.12, 1.06, letter, transform=ax.transAxes, fontweight="bold",
                            fontsize=14)
            if p.get("inset", "none") != "none":
                win = nums(p["inset"])
                loc = p.get("inset_loc", "auto")
                if loc == "auto":
                    loc = least_data_corner(ax, lines)
                ia = ax.inset_axes(INSET_BOXES[loc])
                for ln in lines:
                    ia.plot(*ln.get_data(), color=ln.get_color(), linestyle=ln.get_linestyle(),
                            lw=1.2)
                ia.set_xlim(win[0], win[1])
                if len(win) == 4:
                    ia.set_ylim(win[2], win[3])
                ia.tick_params(labelsize=10)
                ax.indicate_inset_zoom(ia, edgecolor="0.3")
            leg = p.get("legend", "auto")
            if len(series) > 1 and leg != "none":
                if leg == "outside":
                    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1))
                else:
                    ax.legend(loc=LOCS[leg])
        if rows * cols == 1 and f.get("title"):
            axs[0][0].set_title(markup(f["title"]))
        fig.tight_layout()
        fig.savefig(os.path.join(out, name + ".png"), dpi=DPI)
        fig.savefig(os.path.join(out, name + ".svg"))
        plt.close(fig)


if __name__ == "__main__":
    main()
