"""`gdsweep plot movie`: the cavity and its grains from the frames a run wrote (record.particles).

The frames are VTK XML PolyData files in the run's folder RUN.vtk (engine/output/particle_frames.hpp):
grains.pvd / walls.pvd list them with their times. They are read here with a small reader of that
one layout (base64 binary or ASCII DataArrays), so a movie needs numpy and matplotlib only, not VTK.
The picture: the cavity seen from the front (x-z) and from the side (y-z), in the lab frame (the
cavity moves up and down with the primary mass), the cone's section through its axis behind the
grains, the obstacles on top of them, the grains as discs of their radius drawn far to near,
coloured by speed on one scale for the whole movie. MP4 through ffmpeg when it is installed, else
an animated GIF (matplotlib's Pillow writer).
"""
import base64
import os
import shutil
import xml.etree.ElementTree as ET

import numpy as np

from gds_runfile import DataError

_TYPES = {"Float64": "<f8", "Float32": "<f4", "Int64": "<i8", "Int32": "<i4", "UInt64": "<u8", "UInt32": "<u4", "UInt8": "u1"}


def read_pvd(path):
    """[(time, file path)] of a .pvd collection, in time order."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise DataError(f"{path}: cannot read the frame list ({e})") from None
    folder = os.path.dirname(path)
    out = [(float(d.get("timestep")), os.path.join(folder, d.get("file"))) for d in root.iter("DataSet")]
    return sorted(out, key=lambda x: x[0])


def _array(el, header):
    kind = _TYPES.get(el.get("type"))
    if kind is None:
        raise DataError(f"DataArray {el.get('Name')}: type {el.get('type')} not read here")
    text = (el.text or "").strip()
    if el.get("format") == "ascii":
        a = np.array(text.split(), dtype=kind)
    elif el.get("format") == "binary":
        raw = base64.b64decode("".join(text.split()))
        h = np.dtype(header).itemsize
        n = int(np.frombuffer(raw[:h], dtype=header)[0])
        a = np.frombuffer(raw[h:h + n], dtype=kind)
    else:
        raise DataError(f"DataArray {el.get('Name')}: format {el.get('format')} not read here")
    c = int(el.get("NumberOfComponents", "1"))
    return a.reshape(-1, c) if c > 1 else a


def read_vtp(path):
    """A PolyData file as {'points', 'field': {...}, 'point': {...}, 'cell': {...}, 'polys': [[ids]]}."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as e:
        raise DataError(f"{path}: cannot read the frame ({e})") from None
    header = _TYPES[root.get("header_type", "UInt32")]
    out = {"field": {}, "point": {}, "cell": {}, "polys": []}
    fd = root.find("PolyData/FieldData")
    for el in (fd if fd is not None else []):
        out["field"][el.get("Name")] = _array(el, header)
    piece = root.find("PolyData/Piece")
    if piece is None:
        raise DataError(f"{path}: no Piece")
    out["points"] = _array(piece.find("Points/DataArray"), header).reshape(-1, 3)
    for group, key in (("PointData", "point"), ("CellData", "cell")):
        g = piece.find(group)
        for el in (g if g is not None else []):
            out[key][el.get("Name")] = _array(el, header)
    polys = piece.find("Polys")
    if polys is not None:
        arrays = {el.get("Name"): _array(el, header) for el in polys}
        conn, offs = arrays["connectivity"], arrays["offsets"]
        start = 0
        for end in offs:
            out["polys"].append(conn[start:end])
            start = end
    return out


def frames_folder(inp):
    """The frames' folder of a run file (its /particles/@folder beside it, else RUN.vtk) or the folder itself."""
    if os.path.isdir(inp):
        folder = inp
    else:
        if not os.path.exists(inp):
            raise DataError(f"{inp}: no such file or folder")
        folder = os.path.splitext(inp)[0] + ".vtk"
        try:
            import h5py
            with h5py.File(inp, "r") as f:
                if "particles" in f:
                    name = f["particles"].attrs["folder"]
                    name = name.decode() if isinstance(name, bytes) else str(name)
                    folder = os.path.join(os.path.dirname(inp), name)
                else:
                    raise DataError(f"{inp}: no grain frames recorded (run it with --set record.particles=phase "
                                    f"--set record.particles_per_period=20, or =steps; engine/README.md)")
        except OSError as e:
            raise DataError(f"{inp}: not an HDF5 run file ({e})") from None
    if not os.path.isfile(os.path.join(folder, "grains.pvd")):
        raise DataError(f"{folder}: no grains.pvd (the frames of a run with record.particles)")
    return folder


def cone_section(walls):
    """The cone's solid in the plane through its axis, as one polygon in (rho, z - cavity_z), rho
    from -rho_max to rho_max: from the profile the walls file turns about the axis (its points at
    azimuth 0, y = 0, x >= 0), closed along the floor. A projection of the surface would show a
    funnel's hollow as if it were solid; the section shows either orientation as it is. None: no cone."""
    kinds = walls["cell"]["surface"]
    ids = [i for poly, k in zip(walls["polys"], kinds) if k == 3 for i in poly]
    if not ids:
        return None
    cz = float(walls["field"]["cavity_z"][0])
    pts = walls["points"][np.unique(ids)]
    prof = pts[(pts[:, 1] == 0.0) & (pts[:, 0] >= 0.0)][:, [0, 2]] - [0.0, cz]
    prof = np.unique(prof, axis=0)
    prof = prof[np.argsort(prof[:, 0], kind="stable")]
    rho_max = prof[-1, 0]
    left = prof[::-1] * [-1.0, 1.0]
    return np.vstack([[[-rho_max, 0.0]], left, prof, [[rho_max, 0.0]]])


def _outline(walls, kinds):
    """Corners (x0, x1, y0, y1, z0, z1) of the box from its wall polygons' points."""
    ids = np.concatenate([p for p, k in zip(walls["polys"], walls["cell"]["surface"]) if k in kinds])
    pts = walls["points"][ids]
    return pts.min(axis=0), pts.max(axis=0)


def make_movie(a):
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib import animation
    from matplotlib.collections import EllipseCollection, PolyCollection

    if len(a.inputs) != 1:
        raise DataError("movie takes one run file or frames folder")
    folder = frames_folder(a.inputs[0])
    grains = read_pvd(os.path.join(folder, "grains.pvd"))
    walls_list = read_pvd(os.path.join(folder, "walls.pvd")) if os.path.isfile(os.path.join(folder, "walls.pvd")) else []
    if a.every < 1:
        raise DataError(f"--every {a.every}: must be >= 1")
    chosen = list(range(0, len(grains), a.every))
    if not chosen:
        raise DataError(f"{folder}/grains.pvd lists no frames")
    walls_by_t = {t: f for t, f in walls_list}

    out = a.output or (os.path.basename(os.path.normpath(folder)).rsplit(".", 1)[0] + "_movie")
    ext = os.path.splitext(out)[1].lower()
    have_ffmpeg = shutil.which("ffmpeg") is not None and animation.writers.is_available("ffmpeg")
    if ext not in (".mp4", ".gif"):
        out += ".mp4" if have_ffmpeg else ".gif"
        ext = os.path.splitext(out)[1]
    if ext == ".mp4" and not have_ffmpeg:
        raise DataError(f"{out}: an MP4 needs ffmpeg (apt-get install ffmpeg); -o NAME.gif writes a GIF without it")
    out = os.path.abspath(out)  # (ffmpeg gets it as an argument: a name starting with '-' must not read as an option)
    d = os.path.dirname(out)
    if not os.path.isdir(d):
        raise DataError(f"output folder {d} does not exist")

    frames = [read_vtp(grains[i][1]) for i in chosen]
    times = [grains[i][0] for i in chosen]
    walls = [read_vtp(walls_by_t[t]) if t in walls_by_t else None for t in times]
    speeds = np.concatenate([f["point"]["speed"] for f in frames])
    vmax = float(np.percentile(speeds, 99)) if speeds.size else 1.0
    vmax = vmax if vmax > 0 else 1.0
    radius = float(frames[0]["point"]["radius"][0]) if frames[0]["points"].size else 0.0
    all_z = [w["points"][:, 2] for w in walls if w is not None] + [f["points"][:, 2] for f in frames]
    zlo, zhi = min(z.min() for z in all_z) - 2 * radius, max(z.max() for z in all_z) + 2 * radius
    w0 = next((w for w in walls if w is not None), None)
    if w0 is not None:
        lo, hi = _outline(w0, (0, 1, 2))
        half = max(abs(lo[0]), abs(hi[0]), abs(lo[1]), abs(hi[1]))
    else:
        half = float(np.abs(frames[0]["points"][:, :2]).max()) + radius
    pad = 0.15 * half

    views = [("front (x-z)", 0, 1), ("side (y-z)", 1, 0)]  # (title, horizontal axis, depth axis)
    aspect = (zhi - zlo) / (2 * half + 2 * pad)
    pw = 1.7  # panel width (in): a tall cavity gives a tall movie, without margins beside it
    fig, axes = plt.subplots(1, 2, figsize=(2 * pw + 0.7, pw * aspect + 1.3), constrained_layout=True)
    cmap = matplotlib.colormaps["viridis"]
    norm = matplotlib.colors.Normalize(0, vmax)
    artists = []
    for ax, (title, h, _) in zip(axes, views):
        ax.set_xlim(-half - pad, half + pad)
        ax.set_ylim(zlo, zhi)
        ax.set_aspect("equal")
        ax.set_title(title)
        ax.set_xlabel("xy"[h] + " (m)")
        solids = PolyCollection([], facecolor="0.75", edgecolor="0.45", linewidth=0.6, zorder=1)  # the cone's section, behind the grains
        spheres = PolyCollection([], facecolor="0.3", edgecolor="none", zorder=4)  # the obstacles: small, on top to be seen
        box = PolyCollection([], facecolor="none", edgecolor="0.2", linewidth=1.2, zorder=3)
        n = len(frames[0]["points"])  # (the grains are the same in every frame: only offsets and colours change)
        discs = EllipseCollection(np.full(n, 2 * radius), np.full(n, 2 * radius), np.zeros(n), units="xy",
                                  offsets=np.zeros((n, 2)), offset_transform=ax.transData,
                                  cmap=cmap, norm=norm, edgecolor="0.25", linewidth=0.2, zorder=2)
        ax.add_collection(solids)
        ax.add_collection(spheres)
        ax.add_collection(box)
        ax.add_collection(discs)
        artists.append((solids, spheres, box, discs))
    axes[0].set_ylabel("z (m)")
    axes[1].tick_params(labelleft=False)
    fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=cmap), ax=axes, orientation="horizontal", fraction=0.05,
                 aspect=25, label="grain speed (m/s)")
    heading = fig.suptitle("")
    label = a.title or os.path.basename(os.path.normpath(folder)).removesuffix(".vtk")

    section = cone_section(w0) if w0 is not None else None

    def draw(k):
        f, w = frames[k], walls[k]
        p = f["points"]
        for (solids, spheres, box, discs), (_, h, depth) in zip(artists, views):
            if w is not None:
                kinds = w["cell"]["surface"]
                solids.set_verts([] if section is None else [section + [0.0, float(w["field"]["cavity_z"][0])]])
                spheres.set_verts([w["points"][poly][:, [h, 2]] for poly, kind in zip(w["polys"], kinds) if kind == 4])
                lo, hi = _outline(w, (0, 1, 2))
                box.set_verts([[(lo[h], lo[2]), (hi[h], lo[2]), (hi[h], hi[2]), (lo[h], hi[2])]])
            order = np.argsort(-p[:, depth]) if depth == 1 else np.argsort(p[:, depth])  # far to near
            discs.set_offsets(p[order][:, [h, 2]])
            discs.set_array(f["point"]["speed"][order])
        heading.set_text(f"{label}   t = {times[k]:.4f} s")
        return []

    writer = animation.FFMpegWriter(fps=a.fps) if ext == ".mp4" else animation.PillowWriter(fps=a.fps)
    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    anim.save(out, writer=writer, dpi=a.dpi)
    plt.close(fig)
    print(f"wrote {out} ({len(frames)} frames from {folder})")
