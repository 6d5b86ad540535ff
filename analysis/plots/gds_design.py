"""gdsweep plot design DIR: the figures of a design search folder (gdsweep design, sweeps/README.md
"Design search"), from DIR/report.json and the run files of DIR/sweep.

    DIR/design_front.png|pdf      the band objective of every evaluated design against its constraint
                                  margin (-max of the constraint values; >= 0 feasible), the trade-off
                                  front joined, the best feasible design starred, the presets marked
    DIR/design_cavities.png|pdf   side views of the best design's cavity beside the presets', drawn from
                                  the resolved scenes their runs store (box, cone section, obstacles)
"""
import json
import os
import tomllib

import h5py
import matplotlib.pyplot as plt
from matplotlib.patches import Circle, Polygon, Rectangle

from gds_runfile import DataError

# The figures take the plot script's house style (column widths, geometry colours, quantity
# names, save) as the argument `gp`, the module gdsweep_plot.py hands itself: gdsweep_plot
# dispatches `plot design` here, so importing it back would close an import circle.


def _report(folder):
    path = os.path.join(folder, "report.json")
    if not os.path.isfile(path):
        raise DataError(f"{folder}: no report.json (a gdsweep design folder holds one)")
    with open(path, encoding="utf-8") as fh:
        rep = json.load(fh)
    if rep.get("format") != "gdsweep-design":
        raise DataError(f"{path}: not a gdsweep design report")
    return rep


def _scene(run_path):
    """The resolved scene a run file stores (its /scene@toml)."""
    with h5py.File(run_path, "r") as f:
        text = f["scene"].attrs["toml"]
    return tomllib.loads(text.decode() if isinstance(text, bytes) else str(text))


def plot_front(rep, out, gp):
    q = rep["objective"]["quantity"]
    fig, ax = plt.subplots(figsize=(gp.COL1 * 1.3, gp.COL1 * 0.95))
    seen = set()
    pts = []
    for d in rep["designs"]:
        if d["name"] in seen or d["result"]["objective"] is None:
            continue
        seen.add(d["name"])
        pts.append(d)
    front = set(rep["front"])
    for d in pts:
        r = d["result"]
        kind = "feasible" if r["feasible"] and r["verified"] else "unverified" if r["feasible"] else "infeasible"
        style = {"feasible": dict(c="#2ca02c", mfc="#2ca02c"), "infeasible": dict(c="#d62728", mfc="none"),
                 "unverified": dict(c="0.5", mfc="none")}[kind]
        ax.plot(r["margin"], r["objective"], "o", color=style["c"], mfc=style["mfc"], ms=4, zorder=3)
    fr = sorted((d for d in pts if d["name"] in front), key=lambda d: d["result"]["margin"])
    if len(fr) > 1:
        ax.plot([d["result"]["margin"] for d in fr], [d["result"]["objective"] for d in fr], "-", color="0.3", lw=0.8,
                zorder=2, label="front")
    best = rep.get("best")
    if best:
        ax.plot(best["result"]["margin"], best["result"]["objective"], "*", color="k", ms=10, zorder=4, label="best feasible")
    for p in rep["presets"]:
        r = p["result"]
        if r["objective"] is None:
            continue
        colour, marker = gp.geometry_style(p["name"])
        ax.plot(r["margin"], r["objective"], marker, color=colour, ms=6, mec="k", mew=0.5, zorder=5, label=f"preset {p['name']}")
    ax.axvline(0.0, color="0.6", lw=0.7, ls="--", zorder=0)
    ax.plot([], [], "o", color="#2ca02c", ms=4, label="feasible")
    ax.plot([], [], "o", color="#d62728", mfc="none", ms=4, label="infeasible")
    if any(not d["result"]["verified"] for d in pts):
        ax.plot([], [], "o", color="0.5", mfc="none", ms=4, label="unverified")
    ax.set_xlabel("constraint margin (>= 0: feasible)")
    ax.set_ylabel(f"{rep['objective']['reduce']} {gp.QUANTITY_STYLE.get(q, (q, None))[0]} over the band")
    ax.set_title(f"{rep['name']}: {len(pts)} designs", fontsize=8)
    ax.legend(fontsize=6, loc="best")
    gp.save(fig, out, meta={"designs": len(pts), "front": rep["front"], "best": best["name"] if best else None,
                            "presets": [p["name"] for p in rep["presets"]]})


def draw_cavity(ax, sc, title):
    """Side view (x, z) of a cavity from its resolved scene: box, cone section, obstacles (projected)."""
    side, height = sc["box"]["side"], sc["box"]["height"]
    r = sc["particles"]["radius"]
    h = side / 2.0
    ax.add_patch(Rectangle((-h / r, 0.0), side / r, height / r, fill=False, lw=1.0, color="k"))
    cone = sc.get("cone", {})
    if cone.get("enabled"):
        ch, cd = cone["height"] / r, cone["diameter"] / r / 2.0
        if cone.get("orientation") == "funnel":
            for s in (-1.0, 1.0):
                ax.add_patch(Polygon([(s * h / r, 0.0), (s * h / r, ch), (s * cd, ch), (0.0, 0.0)], closed=True,
                                     color="#d62728", alpha=0.5, lw=0))
        else:
            ax.add_patch(Polygon([(-cd, 0.0), (cd, 0.0), (0.0, ch)], closed=True, color="#d62728", alpha=0.5, lw=0))
    ob = sc.get("obstacles", {})
    if ob.get("layout") == "layered":
        c = (h - ob["corner_offset"]) / r
        n = int(ob["layers"])
        for k in range(1, n + 1):
            z = k * height / (n + 1) / r
            for x in (-c, c):
                ax.add_patch(Circle((x, z), ob["radius"] / r, color="#2ca02c", alpha=0.8, lw=0))
    ax.set_xlim(-h / r - 0.5, h / r + 0.5)
    ax.set_ylim(-0.5, height / r + 0.5)
    ax.set_aspect("equal")
    for sp in ax.spines.values():
        sp.set_visible(False)
    ax.set_title(title, fontsize=7)
    ax.set_xlabel("x / r")


def plot_cavities(rep, out, gp):
    items = []
    if rep.get("best"):
        b = rep["best"]
        path = next((p for p in b.get("run_paths", []) if p), "")
        items.append(("best\n" + "\n".join(f"{k.split('.')[-1]} {v:g}" if isinstance(v, (int, float)) and not isinstance(v, bool)
                                             else f"{k.split('.')[-1]} {v}" for k, v in b["params"].items()), path))
    for p in rep["presets"]:
        items.append((f"preset\n{p['name']}", next((x for x in p.get("run_paths", []) if x), "")))
    items = [(t, p) for t, p in items if p and os.path.isfile(p)]
    if not items:
        raise DataError("no run file of the best design or of a preset to draw")
    fig, axes = plt.subplots(1, len(items), figsize=(gp.COL2 * min(1.0, 0.25 * len(items) + 0.1), gp.COL1 * 1.1), squeeze=False)
    for ax, (title, path) in zip(axes[0], items):
        draw_cavity(ax, _scene(path), title)
    axes[0][0].set_ylabel("z / r")
    gp.save(fig, out, meta={"cavities": [t for t, _p in items]})


def plot_design(a, gp):
    folder = a.inputs[0]
    rep = _report(folder)
    base = a.output or os.path.join(folder, "design")
    plot_front(rep, base + "_front", gp)
    plot_cavities(rep, base + "_cavities", gp)
