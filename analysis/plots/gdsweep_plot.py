#!/usr/bin/python3
"""gdsweep plot: the study's figures from run files and sweeps, as PNG and PDF.

    gdsweep_plot.py KIND INPUT... [-o OUT] [options]

KIND: trajectory, phase, poincare, spectrum, twins, response, maps, hysteresis, movie, design (``KIND --help`` for each). OUT is a
path without extension; OUT.png (300 dpi) and OUT.pdf (vector) are both written. Missing data
(file, dataset, column) gives exit code 2 and a message naming it. See analysis/plots/README.md.
"""
import argparse
import json
import logging
import math
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, _HERE)


def _package_dir():
    """The folder holding the gdsweep package that belongs with this script: analysis/python in the
    source tree; installed by `cmake --install`, the folder that python_path beside this script
    names relative to it (PREFIX/share/gdsweep/plots -> PREFIX/lib/python3.X/dist-packages,
    analysis/CMakeLists.txt), for any prefix; None: import it from wherever this python3 finds it
    (a venv or environment it was pip-installed into)."""
    candidates = [os.path.join(_HERE, os.pardir, "python")]
    try:
        with open(os.path.join(_HERE, "python_path"), encoding="utf-8") as fh:
            candidates += [os.path.join(_HERE, line.strip()) for line in fh if line.strip()]
    except OSError:
        pass
    return next((os.path.abspath(c) for c in candidates if os.path.isdir(os.path.join(c, "gdsweep"))), None)


_PKG = _package_dir()
if _PKG:
    sys.path.insert(0, _PKG)

import matplotlib  # noqa: E402

matplotlib.use("Agg")
logging.getLogger("fontTools").setLevel(logging.ERROR)  # font-table timestamp chatter when embedding
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

from gds_runfile import DataError, Run, load_rows, open_runs, store_maps, expand_inputs  # noqa: E402

EXIT_DATA = 2

# Single-column (3.4 in) and double-column (7 in) widths of a journal page.
COL1, COL2 = 3.4, 7.0
GEOMETRY_STYLE = {  # fixed colours/markers so a geometry looks the same in every figure
    "flat": ("#1f77b4", "o"),
    "cone": ("#d62728", "s"),
    "obstacles": ("#2ca02c", "^"),
}
OTHER_STYLES = [("#9467bd", "D"), ("#ff7f0e", "v"), ("#8c564b", "P"), ("#e377c2", "X"), ("#17becf", "<")]


def style():
    plt.rcParams.update({
        "font.size": 9, "axes.labelsize": 9, "axes.titlesize": 9, "legend.fontsize": 8,
        "xtick.labelsize": 8, "ytick.labelsize": 8, "lines.linewidth": 1.2, "lines.markersize": 4,
        "axes.linewidth": 0.8, "xtick.direction": "in", "ytick.direction": "in",
        "xtick.top": True, "ytick.right": True, "legend.frameon": False,
        "savefig.dpi": 300, "savefig.bbox": "tight", "savefig.pad_inches": 0.03,
        "pdf.fonttype": 42, "ps.fonttype": 42, "axes.formatter.useoffset": False,
        "axes.formatter.limits": (-4, 5),
    })


def geometry_style(name, _seen={}):
    if name in GEOMETRY_STYLE:
        return GEOMETRY_STYLE[name]
    if name not in _seen:
        _seen[name] = OTHER_STYLES[len(_seen) % len(OTHER_STYLES)]
    return _seen[name]


def warn(msg):
    print(f"gdsweep plot: note: {msg}", file=sys.stderr)


def save(fig, out, meta=None):
    """OUT.png and OUT.pdf; `meta` (what the figure shows: layout, colour limits, ...) goes into
    the PNG as a JSON text chunk "gdsweep", so that a test can check a figure without reading pixels."""
    base = out[:-4] if out.lower().endswith((".png", ".pdf")) else out
    d = os.path.dirname(base)
    if d and not os.path.isdir(d):
        raise DataError(f"output folder {d} does not exist")
    fig.savefig(f"{base}.png", metadata={"gdsweep": json.dumps(meta)} if meta else None)
    fig.savefig(f"{base}.pdf")
    plt.close(fig)
    print(f"wrote {base}.png, {base}.pdf")


def default_out(kind, inputs):
    stem = os.path.splitext(os.path.basename(os.path.normpath(inputs[0])))[0] if inputs else kind
    return f"{stem}_{kind}"


def grid(n, max_cols=3, w=COL2, aspect=0.85, key=False):
    """n panels in rows of max_cols. With key=True also an axis for the figure's legend: the rest
    of the last row if it is not full, else a thin extra row (constrained layout sizes both)."""
    cols = min(n, max_cols)
    rows = math.ceil(n / cols)
    pw = w / cols if n > 1 else COL1
    extra = key and n == rows * cols
    fig = plt.figure(figsize=(pw * cols, pw * aspect * rows + (0.3 if extra else 0)), constrained_layout=True)
    gs = fig.add_gridspec(rows + extra, cols, height_ratios=[1] * rows + ([0.3 / (pw * aspect)] if extra else []))
    axes = [fig.add_subplot(gs[i // cols, i % cols]) for i in range(n)]
    key_ax = None
    if key:
        key_ax = fig.add_subplot(gs[rows, :] if extra else gs[rows - 1, n % cols:])
        key_ax.axis("off")
    return fig, axes, key_ax


def parse_periods(text):
    try:
        a, b = text.split(":")
        return (float(a) if a else None, float(b) if b else None)
    except ValueError:
        raise argparse.ArgumentTypeError(f"--periods wants A:B (drive periods from t = 0), got {text!r}")


def panel_title(ax, title, info):
    """Run label, and under it the verdict / counts in small grey type (never over the data)."""
    ax.set_title(title, loc="left", pad=11 if info else 4)
    if info:
        ax.annotate(info, xy=(0, 1), xycoords="axes fraction", xytext=(0, 2.5), textcoords="offset points",
                    fontsize=7, color="0.35", ha="left", va="bottom")


# ---------------------------------------------------------------------------------------------
def plot_trajectory(a):
    """Floor and ceiling of the cavity vs t, the grains' vertical extent shaded (MODEL Fig. 2)."""
    if len(a.inputs) != 1:
        raise DataError("trajectory takes one run file")
    r = Run(a.inputs[0])
    t = r.time()
    floor, ceil = r.signal("floor"), r.signal("ceiling")
    top, bottom = r.signal("grain_top"), r.signal("grain_bottom")
    T = r.T
    t_end_period = t[-1] / T
    if a.periods:
        p0, p1 = a.periods
        p1 = t_end_period if p1 is None else p1
        p0 = p1 - 3 if p0 is None else p0
    else:  # the last three whole periods stored
        p1 = math.floor(t_end_period + 1e-9)
        p0 = max(t[0] / T, p1 - 3)
    sel = (t >= p0 * T - 1e-12) & (t <= p1 * T + 1e-12)
    if sel.sum() < 2:
        raise DataError(f"{r.path}: no samples in periods {p0:g}:{p1:g} (stored: {t[0] / T:.3g} to {t_end_period:.3g})")
    tt = t[sel]
    mm = 1e3
    fig, ax = plt.subplots(figsize=(COL2 * 0.72, COL1 * 0.75), constrained_layout=True)
    ax.fill_between(tt, bottom[sel] * mm, top[sel] * mm, color="#f2a541", alpha=0.55, lw=0,
                    label="grains (lowest to highest)")
    ax.plot(tt, bottom[sel] * mm, color="#c4761c", lw=0.6)
    ax.plot(tt, top[sel] * mm, color="#c4761c", lw=0.6)
    ax.plot(tt, ceil[sel] * mm, color="0.15", lw=1.4, label="ceiling")
    ax.plot(tt, floor[sel] * mm, color="#1f4e9c", lw=1.4, label="floor")
    if a.drive and r.has("signals/u"):
        ax.plot(tt, r.signal("u")[sel] * mm, color="0.5", lw=0.8, ls="--", label="platform $u$")
    ax.set_xlabel("time $t$ (s)")
    ax.set_ylabel("height $z$ (mm)")
    ax.set_xlim(tt[0], tt[-1])
    sec = ax.secondary_xaxis("top", functions=(lambda x: x / T, lambda p: p * T))
    sec.set_xlabel("drive periods $t/T$")
    sec.xaxis.set_major_locator(MaxNLocator(integer=True))
    sec.tick_params(direction="in")
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0)
    ax.set_title(a.title or r.label(with_f=True), loc="left")
    save(fig, a.output or default_out("trajectory", a.inputs))


def plot_phase(a):
    """z' vs z over the measured periods, a panel per run, the stroboscopic points marked."""
    runs = open_runs(a.inputs)
    fig, axes, key_ax = grid(len(runs), a.cols, key=True)
    fs = {r.f for r in runs}
    for ax, r in zip(axes, runs):
        t = r.time()
        z, zd = r.signal("z"), r.signal("zdot")
        s = r.measured_slice(t)
        ax.plot(z[s] * 1e3, zd[s], color="#1f4e9c", lw=0.5, alpha=0.8, label="orbit")
        try:
            _, sz, szd = r.strobe()
            ax.plot(sz * 1e3, szd, "o", ms=3.2, mfc="#d62728", mec="white", mew=0.4, zorder=3,
                    label="stroboscopic, phase 0")
        except DataError as e:
            warn(str(e) + ": no stroboscopic points")
        n_periods = (t[s][-1] - t[s][0]) / r.T
        panel_title(ax, r.label(with_f=len(fs) > 1),
                    ", ".join(x for x in (r.verdict_text(), f"{n_periods:.0f} periods") if x))
        ax.set_xlabel("$z$ (mm)")
        ax.set_ylabel("$\\dot z$ (m/s)")
    h, l = axes[0].get_legend_handles_labels()
    key_ax.legend(h, l, loc="center", ncol=len(h), frameon=False)
    if a.title:
        fig.suptitle(a.title)
    save(fig, a.output or default_out("phase", a.inputs))


def plot_poincare(a):
    """(z, z') stroboscopic points of the measured periods, coloured by period, a panel per run."""
    runs = open_runs(a.inputs)
    fig, axes, key_ax = grid(len(runs), a.cols, key=True, aspect=1.0)
    fs = {r.f for r in runs}
    sections = [r.strobe() for r in runs]
    n_max = max(len(z) for _, z, _ in sections)
    sc = None
    for ax, r, (t, z, zd) in zip(axes, runs, sections):
        if len(z) == 0:
            raise DataError(f"{r.path}: /strobe has no measured points")
        if a.orbit:
            tt = r.time()
            s = r.measured_slice(tt)
            ax.plot(r.signal("z")[s] * 1e3, r.signal("zdot")[s], color="0.8", lw=0.4, zorder=1)
        k = np.arange(len(z))
        sc = ax.scatter(z * 1e3, zd, c=k, cmap="viridis", vmin=0, vmax=max(n_max - 1, 1), s=9, lw=0, zorder=3)
        if not a.orbit:
            # A periodic section collapses to a point: do not zoom in on round-off.
            for data, setlim in ((z * 1e3, ax.set_xlim), (zd, ax.set_ylim)):
                c = 0.5 * (data.max() + data.min())
                span = max(data.max() - data.min(), 1e-6 * max(abs(c), 1e-12))
                setlim(c - 0.6 * span, c + 0.6 * span)
        info = ", ".join(x for x in (r.verdict_text(), f"{len(z)} points") if x)
        if len(info) > 30:  # a panel's width at 7 pt: wrap rather than run into the next panel
            info = "\n".join(info.rsplit(", ", 1))
        panel_title(ax, r.label(with_f=len(fs) > 1), info)
        if "\n" in info:
            ax.set_title(ax.get_title(loc="left"), loc="left", pad=19)
        ax.set_xlabel("$z$ at phase 0 (mm)")
        ax.set_ylabel("$\\dot z$ at phase 0 (m/s)")
        ax.xaxis.set_major_locator(MaxNLocator(4))  # few ticks: labels of a narrow panel must not touch
        ax.yaxis.set_major_locator(MaxNLocator(5))
        ax.ticklabel_format(useOffset=True)
    # one colour scale for all panels (the same periods), in the key row
    cb = fig.colorbar(sc, ax=key_ax, orientation="horizontal", fraction=0.9, aspect=40)
    cb.set_label("measured period (drive periods after the transient)", fontsize=8)
    cb.ax.tick_params(labelsize=7)
    if len(fs) == 1:
        key_ax.set_title(f"$f$ = {next(iter(fs)):g} Hz", fontsize=8)
    if a.title:
        fig.suptitle(a.title)
    save(fig, a.output or default_out("poincare", a.inputs), {"panels": len(runs), "colourbars": 1})


def plot_twins(a):
    """Twin runs: the stroboscopic separation of each twin from its run against the periods after the
    perturbation, in units of the attractor size (1 = the size of the whole response), log scale.
    A stable cycle draws the twins down to the grain-jitter floor; chaos carries them up to ~1."""
    import gdsweep  # the package (analysis/python); needs xarray
    files = expand_inputs(a.inputs)
    runs = []
    for p in files:
        r = gdsweep.open_run(p)
        if r.twins is None:
            warn(f"{p}: no twin runs (scene key twins.pairs = 0)")
            continue
        runs.append((p, r))
    if not runs:
        raise DataError("no run with twin runs among the inputs (set twins.pairs > 0 in the scene or plan)")

    def where(pr):  # (geometry, f, U/r): panels in the order of the other figures
        _, r = pr
        g = r.sweep.get("geometry", os.path.basename(pr[0]))
        f = r.sweep.get("f") if isinstance(r.sweep.get("f"), float) else r.scene.get("drive.frequency", math.nan)
        u = r.sweep.get("U_r") if isinstance(r.sweep.get("U_r"), float) else \
            r.scene.get("drive.amplitude", math.nan) / r.scene.get("particles.radius", math.nan)
        return (list(GEOMETRY_STYLE).index(g) if g in GEOMETRY_STYLE else len(GEOMETRY_STYLE), str(g), f, u)
    runs.sort(key=where)
    fig, axes, key_ax = grid(len(runs), a.cols, key=True)
    for ax, (p, r) in zip(axes, runs):
        tw = r.twins
        sz, szd = r.analysis.get("scale_z"), r.analysis.get("scale_zdot")
        if not (isinstance(sz, float) and sz > 0 and isinstance(szd, float) and szd > 0):
            if r.signals is not None and "z" in r.signals and "zdot" in r.signals:
                sz, szd = float(r.signals.z.std()), float(r.signals.zdot.std())
            else:
                raise DataError(f"{p}: no attractor scale (run `gdsweep analyse` on it, or store the z and zdot signals)")
        d = np.sqrt((tw.dz.values / sz) ** 2 + (tw.dzdot.values / szd) ** 2)
        n = tw.n.values
        eps = tw.epsilon_pair.values if "epsilon_pair" in tw else None  # a ladder of kicks: one colour per rung
        rungs = sorted(set(eps.tolist()), reverse=True) if eps is not None else []
        labelled = set()
        for k in range(d.shape[0]):
            start = int(tw.start_period.values[k]) if "start_period" in tw else k
            if rungs:
                j = rungs.index(float(eps[k]))
                label = None if j in labelled else f"kick $\\epsilon$ = {rungs[j]:.3g}"
                labelled.add(j)
                ax.semilogy(n, np.where(d[k] > 0, d[k], np.nan), lw=0.9, marker=".", ms=3, color=f"C{j}", label=label)
            else:
                ax.semilogy(n, np.where(d[k] > 0, d[k], np.nan), lw=0.9, marker=".", ms=3, label=f"from period {start}")
        k_cl, Dk = r.analysis.get("chaos_k"), r.analysis.get("chaos_Dk")
        if isinstance(k_cl, float) and k_cl > 1 and isinstance(Dk, float) and Dk > 0:
            ax.axhline(2 * Dk, color="0.45", lw=0.7, ls="-.", label=f"2 $D_{{{k_cl:.0f}}}$ (within a cluster)")
        # references: two independent points of the section are 2 D1 apart (saturated twins); the floor
        D1 = r.analysis.get("chaos_D1")
        if isinstance(D1, float) and D1 > 0:
            ax.axhline(2 * D1, color="0.35", lw=0.7, ls="--", label="2 $D_1$ (independent points)")
        floor = r.analysis.get("chaos_floor")
        if isinstance(floor, float) and floor > 0:
            ax.axhline(2 * floor, color="0.6", lw=0.7, ls=":", label=f"2 x floor ({r.analysis.get('chaos_floor_source', '')})")
        verdict = r.analysis.get("verdict", "")
        if verdict == "periodic" and isinstance(r.analysis.get("period"), float):
            verdict += f" {r.analysis['period']:.0f}"
        U_r = r.sweep.get("U_r")
        if not isinstance(U_r, float):
            U_r = r.scene.get("drive.amplitude", math.nan) / r.scene.get("particles.radius", math.nan)
        f_Hz = r.sweep.get("f")
        if not isinstance(f_Hz, float):
            f_Hz = r.scene.get("drive.frequency", math.nan)
        panel_title(ax, f"{r.sweep.get('geometry', r.scene_toml and os.path.basename(p).removesuffix('.h5'))}, $U$ = {U_r:.3g}$\\,r$, $f$ = {f_Hz:.3g} Hz",
                    str(verdict))
        ax.set_xlabel("periods after the perturbation")
        if axes.index(ax) % min(len(runs), a.cols) == 0:  # the left column: a label per row, not per panel
            ax.set_ylabel("separation / attractor size")
    # one key for all panels, beneath them: a legend in a panel covers its curves
    handles = {}
    for ax in axes:
        for h, l in zip(*ax.get_legend_handles_labels()):
            handles.setdefault(l, h)
    if handles:
        key_ax.legend(list(handles.values()), list(handles), loc="center", ncol=min(3, len(handles)), fontsize=7)
    if a.title:
        fig.suptitle(a.title)
    save(fig, a.output or default_out("twins", a.inputs), {"panels": len(runs), "legend": "key axis"})


SIGNAL_LABEL = {
    "z": ("z", "mm", 1e3), "zdot": ("\\dot z", "m/s", 1.0), "F": ("F", "N", 1.0),
    "F_part": ("F_{\\mathrm{part}}", "N", 1.0), "Gamma": ("\\Gamma", "m/s$^2$", 1.0),
    "grain_com_z": ("z_{\\mathrm{com}}", "mm", 1e3), "u": ("u", "mm", 1e3),
}


def power_spectrum(x, dt):
    """One-sided Hann spectrum normalised like analysis/spectrum.hpp: sum = mean (w x)^2 / mean w^2."""
    x = x - x.mean()
    n = len(x)
    w = np.hanning(n)
    X = np.fft.rfft(w * x)
    p = np.abs(X) ** 2 / (n * n * np.mean(w * w))
    p[1:] *= 2.0
    if n % 2 == 0:
        p[-1] /= 2.0
    return np.fft.rfftfreq(n, dt), p


def plot_spectrum(a):
    """Power spectrum of a signal over the measured window, harmonics of the drive marked."""
    runs = open_runs(a.inputs)
    fig, ax = plt.subplots(figsize=(COL2 * 0.6, COL1 * 0.72), constrained_layout=True)
    sym, unit, scale = SIGNAL_LABEL.get(a.signal, (a.signal, "", 1.0))
    f_drive = runs[0].f
    fmax = 0.0
    for i, r in enumerate(runs):
        t = r.time()
        x = r.signal(a.signal) * scale
        s = r.measured_slice(t)
        dt = (t[-1] - t[0]) / (len(t) - 1)
        n_per = r.T / dt
        whole = math.floor((s.stop - s.start - 1) / n_per + 0.05)  # whole periods (samples may not fit exactly)
        n = min(s.stop - s.start, int(round(whole * n_per)))
        if n < 16:
            raise DataError(f"{r.path}: fewer than 16 samples of /signals/{a.signal} in the measured window")
        fr, p = power_spectrum(x[s.start:s.start + n], dt)
        fmax = a.fmax * r.f if a.fmax else min(fr[-1], 12.5 * r.f)
        color, _ = geometry_style(r.name) if len(runs) > 1 else ("#1f4e9c", None)
        keep = (fr > 0) & (fr <= fmax)
        ax.semilogy(fr[keep] / r.f if a.relative else fr[keep], p[keep], color=color, lw=0.9,
                    label=r.label(with_f=True) + f" ({n / n_per:.0f} periods)")
    xs = 1.0 if a.relative else f_drive
    kmax = int(fmax / f_drive)
    for k in range(1, kmax + 1):
        ax.axvline(k * xs, color="0.55", lw=0.6, ls=":", zorder=0)
    ax.set_xlim(0, fmax / f_drive * xs)
    sec = ax.secondary_xaxis("top", functions=((lambda v: v, lambda v: v) if a.relative else
                                               (lambda v: v / f_drive, lambda v: v * f_drive)))
    if not a.relative:
        sec.set_xlabel("harmonic $k = f'/f$ (dotted lines)")
        sec.set_xticks(range(0, kmax + 1, max(1, kmax // 12)))
    sec.tick_params(direction="in")
    ax.set_xlabel("frequency / drive frequency" if a.relative else "frequency (Hz)")
    u2 = (f"({unit})$^2$" if "/" in unit else f"{unit}$^2$") if unit else "(signal units)$^2$"
    ax.set_ylabel(f"power of ${sym}$ per bin, {u2}")
    ax.legend(loc="upper right")
    if a.title:
        ax.set_title(a.title, loc="left")
    save(fig, a.output or default_out("spectrum_" + a.signal, a.inputs))


def pick_frequency(freqs, wanted):
    """The frequency to draw: `wanted` (Hz) if there is one, else the one with the most points."""
    fs = sorted({round(f, 9) for f in freqs})
    if wanted is not None:
        near = [f for f in fs if abs(f - wanted) <= 1e-6 * max(1.0, wanted)]
        if not near:
            raise DataError(f"no runs at f = {wanted:g} Hz (have: {', '.join(f'{f:g}' for f in fs)})")
        return near[0]
    if len(fs) > 1:
        counts = {f: sum(1 for x in freqs if abs(x - f) < 1e-9) for f in fs}
        f = max(fs, key=lambda x: (counts[x], -x))
        warn(f"several frequencies ({', '.join(f'{x:g}' for x in fs)} Hz); drawing f = {f:g} Hz "
             "(choose with --frequency)")
        return f
    return fs[0]


BRANCH_STYLE = {"up": ("#1f77b4", ">", "up"), "down": ("#ff7f0e", "<", "down")}


def read_hysteresis_csv(path):
    import csv
    if not os.path.isfile(path):
        raise DataError(f"{path} not found (`gdsweep hysteresis DIR` or `gdsweep maps DIR` writes it)")
    with open(path, newline="") as fh:
        rows = list(csv.DictReader(fh))
    if not rows:
        raise DataError(f"{path} has no rows")
    return rows


def branch_line(ax, x, y, branch):
    """One branch with markers pointing the sweep direction and arrows between its points."""
    color, marker, label = BRANCH_STYLE[branch]
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if branch == "down":
        x, y = x[::-1], y[::-1]
    ax.plot(x, y, color=color, marker=marker, ms=4, lw=1.0, label=label, mec="white", mew=0.3)
    for i in range(len(x) - 1):  # direction of the sweep, one arrow per step
        ax.annotate("", xy=(0.55 * x[i + 1] + 0.45 * x[i], 0.55 * y[i + 1] + 0.45 * y[i]), xytext=(x[i], y[i]),
                    arrowprops=dict(arrowstyle="->", color=color, lw=0.7, shrinkA=0, shrinkB=0))


AXIS_NAME = {"U_r": ("drive amplitude $U/r$", ""), "U": ("drive amplitude $U$", "m"), "f": ("drive frequency $f$", "Hz")}


def axis_text(key, value=None):
    """An axis key as a label with its unit ("drive amplitude $U/r$"), or with a value ("$f$ = 15 Hz")."""
    label, unit = AXIS_NAME.get(key, (key, ""))
    if value is None:
        return label + (f" ({unit})" if unit else "")
    sym = label.split(" ")[-1] if key in AXIS_NAME else key
    return f"{sym} = {value}" + (f" {unit}" if unit else "")


def pair_title(name):
    """A pair's name "flat,f=15" as "flat, $f$ = 15 Hz"."""
    head, *rest = name.split(",")
    return ", ".join([head] + [axis_text(*kv.split("=", 1)) if "=" in kv else kv for kv in rest])


def plot_hysteresis(a):
    """Up and down branches of eta, m/m_p and A_G/g along the continuation axis, a column per
    pair, the bistable points shaded and the jumps marked; the last row m/m_p vs A_G/g."""
    src = a.inputs[0]
    path = os.path.join(src, "maps", "hysteresis.csv") if os.path.isdir(src) else src
    rows = read_hysteresis_csv(path)
    axis = [k for k in rows[0].keys() if k not in ("pair",) and not k.startswith(("up_", "down_", "separation_", "bistable", "interval_"))][0]
    pairs = list(dict.fromkeys(r["pair"] for r in rows))
    metrics = [("eta", "loss factor $\\eta$"), ("mass_ratio", "apparent mass $m/m_p$"), ("A_G_over_g", "$A_\\Gamma/g$")]
    fig, axs = plt.subplots(4, len(pairs), figsize=(max(COL1, 2.4 * len(pairs)), 7.2), squeeze=False, constrained_layout=True)
    num = lambda rr, k: np.array([float(r[k]) for r in rr])
    have_band = have_interval = False
    for j, name in enumerate(pairs):
        rr = [r for r in rows if r["pair"] == name]
        x = num(rr, axis)
        step = float(np.min(np.diff(np.unique(x)))) if len(np.unique(x)) > 1 else 0.0
        intervals = sorted({(float(r["interval_lo"]), float(r["interval_hi"]), r["up_jump_to"], r["down_jump_to"])
                            for r in rr if r["bistable"] == "1"})
        for i, (m, label) in enumerate(metrics):
            ax = axs[i][j]
            for b in ("up", "down"):
                y, sd = num(rr, f"{b}_{m}"), num(rr, f"{b}_{m}_std")
                branch_line(ax, x, y, b)
                if np.any(sd > 0):
                    have_band = True
                    ax.fill_between(x, y - sd, y + sd, color=BRANCH_STYLE[b][0], alpha=0.15, lw=0)
            for lo, hi, up_to, down_to in intervals:
                # the bistable points, to half a step either side (one point would be a zero-width span)
                have_interval = True
                ax.axvspan(lo - 0.5 * step, hi + 0.5 * step, color="0.88", zorder=0)
                for t, c in ((up_to, BRANCH_STYLE["up"][0]), (down_to, BRANCH_STYLE["down"][0])):
                    if t != "nan":
                        ax.axvline(float(t), color=c, lw=0.7, ls="--")
            if j == 0:
                ax.set_ylabel(label)
            if i == 0:
                ax.set_title(pair_title(name), loc="left")
            ax.set_xlabel(axis_text(axis))
            sweep_ticks(ax, x)
        ax = axs[3][j]
        for b in ("up", "down"):
            branch_line(ax, num(rr, f"{b}_A_G_over_g"), num(rr, f"{b}_mass_ratio"), b)
        ax.set_xlabel("scaled acceleration $A_\\Gamma/g$")
        if j == 0:
            ax.set_ylabel("apparent mass $m/m_p$")
    # what the marks are, beside the panels
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    handles = [Line2D([], [], color=BRANCH_STYLE[b][0], marker=BRANCH_STYLE[b][1], mec="white", mew=0.3, ms=5,
                      label=f"{b} branch ({axis_text(axis).split(' ')[-1]} {'increasing' if b == 'up' else 'decreasing'})")
               for b in ("up", "down")]
    if have_band:
        handles.append(Patch(color=BRANCH_STYLE["up"][0], alpha=0.15, lw=0,
                             label="$\\pm$1 standard deviation over seeds (in the branch's colour)"))
    if have_interval:
        handles += [Patch(color="0.88", label="bistable points, $\\pm$ half a step (|up - down| > k s)"),
                    Line2D([], [], color=BRANCH_STYLE["up"][0], ls="--", lw=0.7, label="where the up branch jumps to"),
                    Line2D([], [], color=BRANCH_STYLE["down"][0], ls="--", lw=0.7, label="where the down branch jumps to")]
    fig.legend(handles=handles, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7)
    if a.title:
        fig.suptitle(a.title)
    save(fig, a.output or default_out("hysteresis", a.inputs), {"axis": axis, "legend": [h.get_label() for h in handles]})


# How the figures draw the store's maps: display choices keyed by the names the store writes. A
# quantity or verdict flag not listed here is drawn all the same (its long name, a default colour).
QUANTITY_STYLE = {  # key: (label, colour map); also the order of the panels
    "mass_ratio": ("apparent mass $m/m_p$", "viridis"),
    "eta": ("loss factor $\\eta$", "magma"),
    "A_G_over_g": ("scaled acceleration $A_\\Gamma/g$", "cividis"),
}
VERDICT_STYLE = {  # CF flag word of the verdict map: (colour, cell text; None: from the counts)
    "periodic_1": ("#3b75af", "1"), "periodic_k": ("#8fbbd9", "k"), "quasi_periodic": ("#5aa05a", "QP"),
    "chaotic": ("#c8372d", "C"), "undetermined": ("#b0b0b0", "?"), "mixed": ("#e8a33d", None),
}
OTHER_VERDICT_COLOURS = ["#6f4e7c", "#ca472f", "#0b84a5", "#9dd866"]


def quantity_label(q):
    label = QUANTITY_STYLE.get(q["key"], (q["long_name"], None))[0]
    return label if q["key"] in QUANTITY_STYLE or q["units"] in ("", "1") else f"{label} ({q['units']})"


def ordered_quantities(maps):
    """(key, label, colour map) of every quantity the maps hold: the styled ones first, in
    QUANTITY_STYLE order, then the others in the store's order."""
    seen = {}
    for m in maps:
        for q in m["quantities"]:
            seen.setdefault(q["key"], q)
    known = [k for k in QUANTITY_STYLE if k in seen] + [k for k in seen if k not in QUANTITY_STYLE]
    return [(k, quantity_label(seen[k]), QUANTITY_STYLE.get(k, (None, "viridis"))[1]) for k in known]


def quantity(m, key):
    return next((q for q in m["quantities"] if q["key"] == key), None)


def colour_limits(maps, key):
    """One colour scale per quantity, shared by every map (cavity) that holds it: the finite
    range over all of them (a constant quantity gets a small span around its value)."""
    vals = np.concatenate([np.ravel(q["mean"]) for m in maps if (q := quantity(m, key)) is not None])
    vals = vals[np.isfinite(vals)]
    if len(vals) == 0:
        return (0.0, 1.0)
    lo, hi = float(vals.min()), float(vals.max())
    if hi - lo <= 1e-12 * max(abs(lo), abs(hi), 1e-300):
        d = 0.05 * abs(lo) if lo else 0.5
        lo, hi = lo - d, hi + d
    return (lo, hi)


def verdict_classes(maps):
    """[(code, flag, text, colour)] of the verdict legends the maps carry (the store's CF flags)."""
    out, seen = [], set()
    for m in maps:
        for code, flag, text in (m["verdict"] or {}).get("legend", []):
            if code not in seen:
                seen.add(code)
                colour = VERDICT_STYLE.get(flag, (OTHER_VERDICT_COLOURS[len(out) % len(OTHER_VERDICT_COLOURS)],))[0]
                out.append((code, flag, text, colour))
    return sorted(out)


def verdict_text(m, i, j):
    """A cell's label: the class's short text; a period-k cell its k, a mixed one its chaotic count."""
    v = m["verdict"]
    c = v["codes"][i, j]
    if math.isnan(c):
        return None
    flag = next((fl for code, fl, _ in v["legend"] if code == c), None)
    text = VERDICT_STYLE.get(flag, (None, flag or f"{c:g}"))[1]
    if text == "k" and "chaos_period" in v["extra"] and math.isfinite(v["extra"]["chaos_period"][i, j]):
        text = f"{v['extra']['chaos_period'][i, j]:.0f}"
    if text is None:  # mixed: "2/3 C" = chaotic in 2 of 3 seeds
        ch, an = v["extra"].get("chaotic_runs"), v["extra"].get("analysed_runs")
        text = f"{ch[i, j]:.0f}/{an[i, j]:.0f} C" if ch is not None and an is not None else "mixed"
    return text


def edges(v):
    v = np.asarray(v, float)
    if len(v) == 1:
        d = 0.1 * abs(v[0]) if v[0] else 0.5
        return np.array([v[0] - d, v[0] + d])
    mid = 0.5 * (v[1:] + v[:-1])
    return np.concatenate(([v[0] - (mid[0] - v[0])], mid, [v[-1] + (v[-1] - mid[-1])]))


def geometry_order(names):
    known = list(GEOMETRY_STYLE)
    return sorted(set(names), key=lambda g: (known.index(g) if g in known else len(known), g))


def read_maps(inputs):
    """The maps of one sweep folder's store (sweeps/maps.cpp), cavities in the usual order."""
    if len(inputs) == 1 and not os.path.exists(inputs[0]):
        raise DataError(f"{inputs[0]}: no such file or folder")
    if len(inputs) != 1 or not os.path.isdir(inputs[0]):
        raise DataError("maps are read from a sweep folder's store.h5: give one sweep folder "
                        "(`gdsweep maps DIR` builds its maps from the run files)")
    maps = store_maps(inputs[0])
    if maps is None:
        raise DataError(f"{inputs[0]}: no maps in store.h5 (`gdsweep maps {inputs[0]}` builds them from the run files)")
    order = geometry_order(m["geometry"] for m in maps)
    maps.sort(key=lambda m: (order.index(m["geometry"]), m["name"]))
    return maps


def line_axis(maps):
    """'U_r' or 'f' when every map has one value on the other axis (a one-frequency sweep: lines
    against U/r); None for a grid (heat maps)."""
    if all(len(m["f"]) == 1 for m in maps):
        return "U_r"
    if all(len(m["U_r"]) == 1 for m in maps):
        return "f"
    return None


AXIS_LABEL = {"U_r": "drive amplitude $U/r$", "f": "drive frequency $f$ (Hz)"}


def map_label(m, maps):
    """A map's legend entry: its name without the fixed values all maps share."""
    common = {k: v for k, v in m["fixed"].items() if all(x["fixed"].get(k) == v for x in maps)}
    parts = [m["geometry"]] + [f"{k} = {v}" for k, v in m["fixed"].items() if k not in common]
    return ", ".join(parts)


def map_styles(maps):
    """(colour, marker, line style, fill) per map: the geometry's colour and marker; maps of one
    geometry (other axes, e.g. branch) told apart by line style and open markers."""
    out, count = [], {}
    for m in maps:
        colour, marker = geometry_style(m["geometry"])
        k = count.get(m["geometry"], 0)
        count[m["geometry"]] = k + 1
        out.append((colour, marker, ("-", "--", ":", "-.")[k % 4], k % 2 == 0))
    return out


def seeds_per_point(m):
    """Successful runs per cell (its seeds), from the store's counts; None if it has none."""
    c = m["counts"]
    return c["runs"] - c.get("failed", 0) if "runs" in c else None


def draw_lines(ax, maps, key, axis, meta):
    """One curve per map against the control axis, points in axis order, the seeds' standard
    deviation (the store's ancillary <key>_std) as error bars where a point has several seeds."""
    for m, (colour, marker, ls, filled) in zip(maps, map_styles(maps)):
        q = quantity(m, key)
        if q is None:
            continue
        pick = (lambda g: g[:, 0]) if axis == "U_r" else (lambda g: g[0, :])
        x, y = m[axis], pick(q["mean"])
        n = seeds_per_point(m)
        e = None
        if q["std"] is not None and n is not None and np.nanmax(pick(n)) > 1:
            e = np.where(np.isfinite(pick(q["std"])), pick(q["std"]), 0.0)
            meta["error_bars"].add(key)
        ax.errorbar(x, y, yerr=e, color=colour, marker=marker, ls=ls, mfc=colour if filled else "white",
                    mec=colour if not filled else "white", mew=0.6, ms=4.5, capsize=2, elinewidth=0.8,
                    label=map_label(m, maps))


def line_note(maps, axis, meta):
    """The legend's title: the value of the axis held fixed, and what the error bars are."""
    other = "f" if axis == "U_r" else "U_r"
    vals = sorted({float(m[other][0]) for m in maps})
    note = (f"$f$ = {vals[0]:g} Hz" if other == "f" else f"$U/r$ = {vals[0]:g}") if len(vals) == 1 else ""
    if meta["error_bars"]:
        note += ("\n" if note else "") + "error bars: standard deviation\nover seeds"
    elif any(seeds_per_point(m) is not None for m in maps):
        note += ("\n" if note else "") + "one seed per point: no error bars"
    return note or None


def sweep_ticks(ax, xs):
    xs = sorted({float(x) for x in xs})
    if len(xs) <= 12:  # ticks on the sweep's values
        ax.set_xticks(xs, [f"{x:g}" for x in xs])


def plot_maps(a):
    """The store's maps per cavity: every mapped quantity and the chaos verdict. Over a (U, f) grid
    heat maps, one colour scale per quantity shared by the cavities; where an axis has one value,
    curves against the other with seed error bars."""
    maps = read_maps(a.inputs)
    quantities = ordered_quantities(maps)
    have_verdict = any(m["verdict"] is not None for m in maps)
    if not have_verdict:
        warn("no chaos verdicts in the store's maps: run `gdsweep analyse` on the runs, then `gdsweep maps DIR`")
    axis = line_axis(maps)
    meta = {"layout": "lines" if axis else "heat", "axis": axis or "U_r,f", "maps": [m["name"] for m in maps],
            "quantities": [k for k, _, _ in quantities], "error_bars": set(), "colour_limits": {}}
    fig = (maps_as_lines if axis else maps_as_heat)(maps, quantities, have_verdict, axis, meta)
    warnings = sorted({f"{m['name']}: {m['warning']}" for m in maps if m.get("warning")})
    if warnings:  # the maps of short or coarse runs say so on the figure
        warn("; ".join(warnings))
        fig.supxlabel("warning: " + "\n".join(warnings), fontsize=5.5, color="#a03020")  # (laid out below the panels)
    if a.title:
        fig.suptitle(a.title)
    meta["error_bars"] = sorted(meta["error_bars"])
    save(fig, a.output or default_out("maps", a.inputs), meta)


def verdict_strip(ax, maps, axis):
    """The verdict of each map's cells along the control axis: a row of marks per map."""
    classes = verdict_classes(maps)
    colour = {c: col for c, _, _, col in classes}
    for row, m in enumerate(maps):
        if m["verdict"] is None:
            continue
        codes = m["verdict"]["codes"]
        for i, x in enumerate(m[axis]):
            ij = (i, 0) if axis == "U_r" else (0, i)
            c = codes[ij]
            if math.isnan(c):
                continue
            ax.scatter([x], [row], s=150, marker="s", color=colour.get(c, "0.5"), zorder=3)
            ax.text(x, row, verdict_text(m, *ij), ha="center", va="center", fontsize=5.5, zorder=4,
                    color="white" if colour.get(c) in ("#3b75af", "#c8372d") else "black")
    ax.set_yticks(range(len(maps)), [map_label(m, maps) for m in maps])
    ax.set_ylim(len(maps) - 0.5, -0.5)
    ax.tick_params(axis="y", length=0)
    ax.margins(x=0.12)
    ax.set_title("chaos verdict")
    return classes


def verdict_handles(classes):
    handles = [plt.Rectangle((0, 0), 1, 1, color=c) for _, _, _, c in classes]
    return handles, [t for _, _, t, _ in classes]


def maps_as_lines(maps, quantities, have_verdict, axis, meta):
    n = len(quantities) + (1 if have_verdict else 0)
    cols = min(n, 2 if n == 4 else 3)
    rows = math.ceil(n / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(COL2, 2.3 * rows + 0.5), squeeze=False, constrained_layout=True)
    axes = axes.ravel()
    for ax, (key, label, _) in zip(axes, quantities):
        draw_lines(ax, maps, key, axis, meta)
        ax.set_title(label)
        ax.set_xlabel(AXIS_LABEL[axis])
    handles, labels = axes[0].get_legend_handles_labels()
    if have_verdict:
        ax = axes[len(quantities)]
        classes = verdict_strip(ax, maps, axis)
        ax.set_xlabel(AXIS_LABEL[axis])
        vh, vl = verdict_handles(classes)
        handles, labels = handles + vh, labels + vl
    for ax in axes[n:]:
        ax.axis("off")
    for ax in axes[:n]:
        sweep_ticks(ax, [x for m in maps for x in m[axis]])
    note = line_note(maps, axis, meta)
    # beside the panels, so no curve is covered (savefig's tight box takes it in)
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=7, title=note,
               title_fontsize=7, alignment="left")
    return fig


def scattered(m):
    """A map of scattered points (a refined sweep, sweeps/README.md "Refinement"): the finest grid's
    values with cells that were not run; None for a full grid."""
    runs = m["counts"].get("runs")
    return None if runs is None or np.all(runs > 0) else runs > 0


def points_run(ax, m, run, eta=None):
    """The points actually run, and eta's contours through them (a triangulation of the points)."""
    ii, kk = np.nonzero(run)
    ax.scatter(m["U_r"][ii], m["f"][kk], s=2.0, c="black", lw=0, zorder=5)
    if eta is None:
        return
    ok = run & np.isfinite(eta)
    oi, ok_ = np.nonzero(ok)
    if len(oi) >= 4 and len(set(oi)) > 1 and len(set(ok_)) > 1:
        cs = ax.tricontour(m["U_r"][oi], m["f"][ok_], eta[oi, ok_], levels=6, colors="black", linewidths=0.5, zorder=4)
        ax.clabel(cs, fontsize=5, fmt="%.2g")


def maps_as_heat(maps, quantities, have_verdict, _axis, meta):
    ncol = len(quantities) + (1 if have_verdict else 0)
    w = min(COL2 * 1.25, 2.15 * ncol)
    fig, axes = plt.subplots(len(maps), ncol, figsize=(w, 1.85 * len(maps) + 0.8), squeeze=False,
                             constrained_layout=True)
    for j, (key, label, cmap) in enumerate(quantities):
        lo, hi = colour_limits(maps, key)
        meta["colour_limits"][key] = [lo, hi]
        pc = None
        for irow, m in enumerate(maps):
            ax = axes[irow][j]
            q = quantity(m, key)
            if q is None:
                continue
            run = scattered(m)
            if run is not None:  # a refined map: shaded between the points run (a triangulation), and the points
                ii, kk = np.nonzero(run & np.isfinite(q["mean"]))
                if len(ii) >= 3 and len(set(ii)) > 1 and len(set(kk)) > 1:
                    pc = ax.tripcolor(m["U_r"][ii], m["f"][kk], q["mean"][ii, kk], cmap=cmap, vmin=lo, vmax=hi, shading="gouraud")
                points_run(ax, m, run)
                continue
            pc = ax.pcolormesh(edges(m["U_r"]), edges(m["f"]), np.ma.masked_invalid(q["mean"].T), cmap=cmap,
                               vmin=lo, vmax=hi, shading="flat")
            if len(m["U_r"]) * len(m["f"]) <= 64:
                for i, u in enumerate(m["U_r"]):
                    for k, fq in enumerate(m["f"]):
                        v = q["mean"][i, k]
                        if not math.isnan(v):
                            lum = np.mean(pc.cmap(pc.norm(v))[:3])
                            ax.text(u, fq, f"{v:.2g}", ha="center", va="center", fontsize=6,
                                    color="black" if lum > 0.5 else "white")
        axes[0][j].set_title(label)
        if pc is not None:  # one scale per quantity, under its column
            cb = fig.colorbar(pc, ax=list(axes[:, j]), location="bottom", fraction=0.05, pad=0.02, aspect=25)
            cb.ax.tick_params(labelsize=7)
            cb.ax.xaxis.set_major_locator(MaxNLocator(4))
    if have_verdict:
        classes = verdict_classes(maps)
        codes = [c for c, _, _, _ in classes]
        cmap = ListedColormap([c for _, _, _, c in classes])
        mids = [0.5 * (x + y) for x, y in zip(codes, codes[1:])]  # one colour per code, whatever the codes
        norm = BoundaryNorm([codes[0] - 0.5] + mids + [codes[-1] + 0.5], cmap.N)
        for irow, m in enumerate(maps):
            ax = axes[irow][-1]
            if m["verdict"] is None:
                continue
            codes, run = m["verdict"]["codes"], scattered(m)
            if run is not None:  # a refined map: verdict regions, eta's contours, the points run
                codes = m["verdict"]["extra"].get("chaos_verdict_regions", codes)  # (sweeps/maps.cpp: the nearest point's verdict)
                q = quantity(m, "eta")
                points_run(ax, m, run, q["mean"] if q is not None else None)
                meta.setdefault("scattered", []).append(m["name"])
            ax.pcolormesh(edges(m["U_r"]), edges(m["f"]), np.ma.masked_invalid(codes.T), cmap=cmap,
                          norm=norm, shading="flat")
            if len(m["U_r"]) * len(m["f"]) <= 64 and run is None:
                for i, u in enumerate(m["U_r"]):
                    for k, fq in enumerate(m["f"]):
                        txt = verdict_text(m, i, k)
                        if txt is not None:
                            c = m["verdict"]["codes"][i, k]
                            dark = next((col for cc, _, _, col in classes if cc == c), "") in ("#3b75af", "#c8372d")
                            ax.text(u, fq, txt, ha="center", va="center", fontsize=6, color="white" if dark else "black")
        axes[0][-1].set_title("chaos verdict")
        handles, labels = verdict_handles(classes)
        handles.append(plt.Rectangle((0, 0), 1, 1, fc="white", ec="0.82", hatch="////"))
        labels.append("no successful run")
        axes[0][-1].legend(handles, labels, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=7)
    for irow, m in enumerate(maps):
        xe, ye = edges(m["U_r"]), edges(m["f"])
        for ax in axes[irow]:
            ax.set_facecolor("white")
            ax.patch.set_hatch("////")  # cells without a successful run
            ax.patch.set_edgecolor("0.82")
            ax.set_xlim(xe[0], xe[-1])
            ax.set_ylim(ye[0], ye[-1])
            full = scattered(m) is None
            if len(m["U_r"]) <= 12 and full:  # ticks on the grid's values
                ax.set_xticks(m["U_r"], [f"{u:g}" for u in m["U_r"]])
            if len(m["f"]) <= 12 and full:
                ax.set_yticks(m["f"], [f"{v:g}" for v in m["f"]])
            ax.set_xlabel("$U/r$")
            ax.tick_params(direction="out", top=False, right=False)
        axes[irow][0].set_ylabel(f"{m['name']}\n$f$ (Hz)")
    return fig


RESPONSE = ("mass_ratio", "eta", "A_G_over_g")  # the paper's Fig. 3, with the drive's outcome A_G/g beside it


def plot_response(a):
    """m/m_p, eta and A_G/g against the drive amplitude U/r at one f, a curve per cavity (MODEL
    Fig. 3 drawn against the control: A_G/g is an outcome, so it gets its own panel instead of
    being the axis). From a sweep folder its store's maps: the seed mean, the seeds' standard
    deviation as error bars. From run files or CSV tables: one point per run, joined in U order
    only where each U has one run."""
    maps = None
    if len(a.inputs) == 1 and os.path.isdir(a.inputs[0]):
        maps = store_maps(a.inputs[0])
    fig, axes = plt.subplots(1, 3, sharex=True, figsize=(COL2, COL1 * 0.72), constrained_layout=True)
    meta = {"axis": "U_r", "quantities": list(RESPONSE), "error_bars": set()}
    if maps is not None:
        f = pick_frequency([float(x) for m in maps for x in m["f"]], a.frequency)
        chosen = []
        for m in maps:
            k = int(np.argmin(abs(m["f"] - f)))
            if abs(m["f"][k] - f) > 1e-6 * max(1.0, f):
                continue
            cut = dict(m, f=m["f"][k:k + 1], quantities=[dict(q, mean=q["mean"][:, k:k + 1],
                       std=None if q["std"] is None else q["std"][:, k:k + 1]) for q in m["quantities"]])
            chosen.append(cut)
        order = geometry_order(m["geometry"] for m in chosen)
        chosen.sort(key=lambda m: (order.index(m["geometry"]), m["name"]))
        for ax, key in zip(axes, RESPONSE):
            if not any(quantity(m, key) is not None for m in chosen):
                raise DataError(f"{a.inputs[0]}/store.h5: no map of {key}")
            draw_lines(ax, chosen, key, "U_r", meta)
            sweep_ticks(ax, [x for m in chosen for x in m["U_r"]])
        meta["source"] = "store maps"
        note = line_note(chosen, "U_r", meta)
        a_min = min((np.nanmin(q["mean"]) for m in chosen if (q := quantity(m, "A_G_over_g")) is not None), default=0)
    else:
        rows = load_rows(a.inputs, warn)
        f = pick_frequency([r["f"] for r in rows], a.frequency)
        rows = [r for r in rows if abs(r["f"] - f) < 1e-6 * max(1.0, f)]
        if any(math.isnan(r.get("U_r", math.nan)) for r in rows):
            raise DataError("the response is drawn against U/r: the rows need a U_r column")
        for g in geometry_order(r["geometry"] for r in rows):
            pts = sorted((r for r in rows if r["geometry"] == g), key=lambda r: r["U_r"])
            x = np.array([r["U_r"] for r in pts])
            joined = len(set(x.tolist())) == len(x)  # replicates: points only (their mean is the store's)
            color, marker = geometry_style(g)
            for ax, key in zip(axes, RESPONSE):
                ax.plot(x, [r[key] for r in pts], marker=marker, color=color, ls="-" if joined else "none", label=g,
                        mfc=color, mec="white", mew=0.4, ms=5)
        for ax in axes:
            sweep_ticks(ax, [r["U_r"] for r in rows])
        meta["source"] = "rows"
        replicated = len({(r["geometry"], r["U_r"]) for r in rows}) < len(rows)
        note = f"$f$ = {f:g} Hz" + ("\none point per run (seed means and\nerror bars: give the sweep folder)" if replicated else "")
        a_min = min(r["A_G_over_g"] for r in rows)
    for ax, key in zip(axes, RESPONSE):
        ax.set_title(QUANTITY_STYLE[key][0])
        ax.set_xlabel(AXIS_LABEL["U_r"])
    axes[0].axhline(1.0, color="0.6", lw=0.7, ls="--", zorder=0)   # m/m_p = 1: the grains move with the cavity
    axes[1].axhline(0.0, color="0.6", lw=0.7, ls="--", zorder=0)   # no dissipation
    if a_min < 2.0:
        axes[2].axhline(1.0, color="0.6", lw=0.7, ls=":", zorder=0)  # A_G = g: grains start to leave the floor
    if a.logx:
        axes[0].set_xscale("log")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="center left", bbox_to_anchor=(1.0, 0.5), title=note, title_fontsize=7,
               fontsize=7, alignment="left")
    if a.title:
        fig.suptitle(a.title)
    meta["error_bars"] = sorted(meta["error_bars"])
    meta["frequency"] = f
    save(fig, a.output or default_out("response", a.inputs), meta)


# ---------------------------------------------------------------------------------------------
def build_parser():
    p = argparse.ArgumentParser(prog="gdsweep plot", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog="Each KIND has its own --help. Exit codes: 0 done, 2 missing data or bad arguments.")
    sub = p.add_subparsers(dest="kind", metavar="KIND", required=True)

    def common(sp, inputs_help):
        sp.add_argument("inputs", nargs="+", metavar="INPUT", help=inputs_help)
        sp.add_argument("-o", "--output", help="output path without extension (OUT.png and OUT.pdf are written); "
                                               "default: <first input>_<kind> in the current folder")
        sp.add_argument("--title", help="figure title (default: from the run)")
        sp.add_argument("--select", action="append", default=[], metavar="KEY=VALUE",
                        help="only the runs with geometry=NAME, U_r=X (units of r) or f=X (Hz); "
                             "repeatable; with a sweep folder as INPUT, e.g. --select U_r=0.75")

    def kind(name, help, inputs_help, func, panels=False):
        """A KIND's parser with the common arguments (and --cols for a figure of panels)."""
        sp = sub.add_parser(name, help=help)
        common(sp, inputs_help)
        if panels:
            sp.add_argument("--cols", type=int, default=3, help="panels per row (default 3)")
        sp.set_defaults(func=func)
        return sp

    sp = kind("trajectory", "floor, ceiling and the grains' vertical extent vs t (paper Fig. 2)", "one run file", plot_trajectory)
    sp.add_argument("--periods", type=parse_periods, metavar="A:B",
                    help="window in drive periods from t = 0, e.g. 10:13 (default: the last 3 stored)")
    sp.add_argument("--drive", action="store_true", help="also draw the platform displacement u")

    kind("phase", "z' vs z over the measured periods, a panel per run (paper Fig. 4)", "run files, one panel each", plot_phase,
         panels=True)

    sp = kind("poincare", "stroboscopic (z, z') points of the measured periods", "run files, one panel each", plot_poincare,
              panels=True)
    sp.add_argument("--orbit", action="store_true", help="draw the continuous orbit behind the points")

    sp = kind("spectrum", "power spectrum of a stored signal, harmonics of the drive marked", "run files (overlaid)", plot_spectrum)
    sp.add_argument("--signal", default="z", help="signal under /signals (default z; e.g. F, F_part, grain_com_z)")
    sp.add_argument("--fmax", type=float, help="upper limit in multiples of the drive frequency (default 12.5)")
    sp.add_argument("--relative", action="store_true", help="frequency axis in units of the drive frequency")

    kind("twins", "twin runs: separation from the run against periods after the perturbation",
         "run files or sweep folders, one panel per run with twins", plot_twins, panels=True)

    sp = kind("response", "m/m_p, eta and A_G/g vs U/r at fixed f, one curve per geometry (paper Fig. 3)",
              "a sweep folder, run files, or summary CSV files", plot_response)
    sp.add_argument("--frequency", type=float, help="drive frequency to draw, Hz (default: the one with most runs)")
    sp.add_argument("--logx", action="store_true", help="logarithmic U/r axis")

    kind("maps", "the store's maps (m/m_p, eta, A_G/g, ... and the chaos verdict) over (U, f) per geometry",
         "a sweep folder (its store.h5 maps: `gdsweep maps DIR` builds them)", plot_maps)

    sp = sub.add_parser("movie", help="MP4 (ffmpeg) or GIF of the cavity and grains from a run's frames (record.particles)")
    sp.add_argument("inputs", nargs=1, metavar="RUN_OR_DIR", help="a run file (its frames in RUN.vtk beside it) or the frames folder")
    sp.add_argument("-o", "--output", help="OUT.mp4 or OUT.gif (no extension: .mp4 if ffmpeg is installed, else .gif); "
                                           "default: <folder>_movie in the current folder")
    sp.add_argument("--title", help="label above the frames (default: the folder's name)")
    sp.add_argument("--fps", type=int, default=20, help="frames per second (default 20)")
    sp.add_argument("--every", type=int, default=1, help="use every N-th written frame (default 1: all)")
    sp.add_argument("--dpi", type=int, default=100, help="resolution (default 100)")
    sp.set_defaults(func=lambda a: __import__("gds_movie").make_movie(a), select=[])

    kind("hysteresis", "up and down branches of a continuation sweep, bistable intervals and jumps",
         "a sweep folder (its maps/hysteresis.csv) or a hysteresis.csv", plot_hysteresis)

    sp = sub.add_parser("design", help="a design search (gdsweep design): objective against constraint margin with the "
                                       "front, and the best cavity beside the presets (gds_design.py)")
    sp.add_argument("inputs", nargs=1, metavar="DIR", help="a gdsweep design folder (its report.json)")
    sp.add_argument("-o", "--output", help="output path prefix (default DIR/design: DIR/design_front.*, DIR/design_cavities.*)")
    sp.set_defaults(func=lambda a: __import__("gds_design").plot_design(a, sys.modules[__name__]), select=[])
    return p


def select_runs(inputs, selections):
    """The run files among inputs (files or sweep folders) whose geometry, U_r and f match."""
    wanted = []
    for sel in selections:
        key, sep, value = sel.partition("=")
        if not sep or key not in ("geometry", "U_r", "f"):
            raise DataError(f"--select {sel!r}: want geometry=NAME, U_r=X or f=X")
        if key != "geometry":
            try:
                value = float(value)
            except ValueError:
                raise DataError(f"--select {sel!r}: {value!r} is not a number")
        wanted.append((key, value))
    chosen = []
    for p in expand_inputs(inputs):
        r = Run(p)
        try:
            ok = all(r.name == v if k == "geometry" else math.isclose(getattr(r, k), v, rel_tol=1e-6)
                     for k, v in wanted)
        finally:
            r.close()
        if ok:
            chosen.append(p)
    if not chosen:
        raise DataError("no run matches --select " + " ".join(selections))
    return chosen


def main(argv=None):
    args = build_parser().parse_args(argv)
    style()
    try:
        if args.select:
            args.inputs = select_runs(args.inputs, args.select)
        args.func(args)
    except DataError as e:
        print(f"gdsweep plot: error: {e}", file=sys.stderr)
        return EXIT_DATA
    except (KeyError, OSError) as e:
        print(f"gdsweep plot: error: {e}", file=sys.stderr)
        return EXIT_DATA
    return 0


if __name__ == "__main__":
    sys.exit(main())
