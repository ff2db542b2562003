"""An animation of a run's map, from its log: the track, plans, contacts and sonar as they
unfold over a fixed background (bathymetry, no-go depth, legs, depth colourbar).

GIF frames share one palette: the colours of the plan kinds, contacts, no-go line and the
track's time scale are put in it first, the rest of the 256 entries come from a median cut
of sample frames, and no frame is dithered, so that lines keep their colour (an adaptive
palette per frame turns thin coloured lines into the nearest blue or brown). An ``.mp4``
path is written with matplotlib's ffmpeg writer when ``ffmpeg`` is installed.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import to_rgb
from PIL import Image

from mtvsim.core.errors import InputError
from mtvsim.io.log import LogReader
from mtvsim.plot.bathymetry_map import draw_bathymetry
from mtvsim.plot.run_map import (
    CONTACT_COLOR,
    NO_GO_COLOR,
    PLAN_STYLES,
    TRACK_CMAP,
    draw_contacts,
    draw_detections,
    draw_legs,
    draw_no_go,
    draw_plans,
    draw_track,
    sonar_wedge,
    time_norm,
)

__all__ = ["ANIMATION_FIGSIZE", "key_colors", "save_animation"]

ANIMATION_FIGSIZE = (7.0, 6.0)
"""Size of a frame [in] (at ``dpi`` 90: 630 × 540 px)."""


def key_colors() -> list[tuple[int, int, int]]:
    """The colours a frame's palette must hold exactly (8-bit RGB)."""
    cols = [s["color"] for s in PLAN_STYLES.values()]
    cols += [CONTACT_COLOR, NO_GO_COLOR, "#000000", "#ffffff", "#1b7f74"]
    cmap = plt.get_cmap(TRACK_CMAP)
    rgb = [to_rgb(c) for c in cols] + [cmap(x)[:3] for x in np.linspace(0, 1, 24)]
    return [tuple(round(255 * v) for v in c) for c in rgb]


def _palette_image(samples: list[Image.Image]) -> Image.Image:
    keys = key_colors()
    strip = Image.new("RGB", (samples[0].width, samples[0].height * len(samples)))
    for k, s in enumerate(samples):
        strip.paste(s, (0, k * s.height))
    rest = strip.quantize(256 - len(keys), method=Image.Quantize.MEDIANCUT)
    colors = list(keys)
    pal = rest.getpalette()[: 3 * (256 - len(keys))]
    colors += [tuple(pal[i : i + 3]) for i in range(0, len(pal), 3)]
    flat = [v for c in colors[:256] for v in c]
    img = Image.new("P", (1, 1))
    img.putpalette(flat + [0] * (768 - len(flat)))
    return img


def save_animation(
    log_path: str | Path,
    out_path: str | Path,
    *,
    frames: int = 60,
    fps: int = 8,
    dpi: int = 90,
    progress: Callable[[int, int], None] | None = None,
) -> Path:
    """Write the map of a run as it unfolds, ``frames`` snapshots evenly spaced in time.

    Parameters
    ----------
    log_path : path
        The run log.
    out_path : path
        ``.gif`` (shared palette, no dithering) or ``.mp4`` (needs ``ffmpeg`` on PATH).
    frames, fps, dpi : int
        Snapshots, frames per second and resolution [dots per inch].
    progress : callable, optional
        Called as ``progress(k, frames)`` after each frame is drawn.
    """
    out = Path(out_path)
    mp4 = out.suffix.lower() == ".mp4"
    if mp4 and shutil.which("ffmpeg") is None:
        raise InputError(f"{out}: writing .mp4 needs ffmpeg on PATH; give a .gif path instead")
    if not mp4 and out.suffix.lower() != ".gif":
        raise InputError(f"{out}: the animation is a .gif (or .mp4 with ffmpeg); rename it")
    with LogReader(log_path) as log:
        if not log.has("vehicle/t") or len(log.array("vehicle/t")) < 2:
            raise InputError(f"{log_path}: the log has no track to animate")
        t_end = float(log.array("vehicle/t")[-1])
        times = np.linspace(t_end / frames, t_end, frames)
        norm = time_norm(log)
        fig, ax = plt.subplots(figsize=ANIMATION_FIGSIZE, layout="constrained")
        depth = log.array("environment/bathymetry")
        cell = float(log.dataset_attrs("environment/bathymetry")["cell_m"])
        image = draw_bathymetry(ax, depth, cell_m=cell, colorbar=False, label_contours=False)
        cb = fig.colorbar(image, ax=ax, shrink=0.8, pad=0.01)
        cb.set_label("depth [m]")
        cb.ax.invert_yaxis()
        draw_no_go(ax, log, label=False)
        draw_legs(ax, log)
        _zoom(ax, log, depth.shape, cell)
        title = ax.set_title(f"t = {t_end:5.0f} s of {t_end:.0f} s", fontsize=10)
        # Fix the layout once so that every frame has the same geometry.
        fig.canvas.draw()
        fig.set_layout_engine("none")
        total = len(times)

        def overlay(t: float) -> list:
            arts = []
            arts += _live_sonar(ax, log, t)
            arts += draw_detections(ax, log, t, norm)
            arts += draw_plans(ax, log, t)
            arts += draw_track(ax, log, t, norm)
            arts += draw_contacts(ax, log, t)
            title.set_text(f"t = {t:5.0f} s of {t_end:.0f} s")
            return arts

        if mp4:
            from matplotlib.animation import FFMpegWriter

            writer = FFMpegWriter(fps=fps)
            with writer.saving(fig, str(out), dpi):
                for k, t in enumerate(times):
                    arts = overlay(float(t))
                    writer.grab_frame()
                    _remove(arts)
                    if progress:
                        progress(k + 1, total)
        else:
            rgb: list[Image.Image] = []
            for k, t in enumerate(times):
                arts = overlay(float(t))
                fig.canvas.draw()
                buf = np.asarray(fig.canvas.buffer_rgba())[..., :3]
                rgb.append(Image.fromarray(buf.copy()))
                _remove(arts)
                if progress:
                    progress(k + 1, total)
            pal = _palette_image([rgb[0], rgb[len(rgb) // 2], rgb[-1]])
            pframes = [f.quantize(palette=pal, dither=Image.Dither.NONE) for f in rgb]
            pframes[0].save(
                out,
                save_all=True,
                append_images=pframes[1:],
                duration=int(1000 / fps),
                loop=0,
                optimize=False,
            )
        plt.close(fig)
    return out


def _zoom(ax, log: LogReader, shape: tuple[int, int], cell: float, margin_m: float = 500.0) -> None:
    """Limit the view to the square around the track, the start and the legs (plus
    ``margin_m`` [m]), inside the map: the run, not the whole bay, fills the frame."""
    e = np.r_[log.array("vehicle/east"), log.array("mission/leg_points")[:, 0]]
    n = np.r_[log.array("vehicle/north"), log.array("mission/leg_points")[:, 1]]
    start = log.array("mission/start")
    e, n = np.r_[e, start[0]], np.r_[n, start[1]]
    half = 0.5 * max(float(np.ptp(e)), float(np.ptp(n))) + margin_m
    ce, cn = 0.5 * (e.min() + e.max()), 0.5 * (n.min() + n.max())
    width, height = shape[1] * cell, shape[0] * cell
    half = min(half, 0.5 * width, 0.5 * height)
    ce = float(np.clip(ce, half, width - half))
    cn = float(np.clip(cn, half, height - half))
    ax.set_xlim(ce - half, ce + half)
    ax.set_ylim(cn - half, cn + half)


def _live_sonar(ax, log: LogReader, t: float) -> list:
    """The sonar's field of view at its last scan up to ``t`` [s]."""
    if not log.has("sonar/t"):
        return []
    st = log.array("sonar/t")
    i = int(np.searchsorted(st, t, side="right")) - 1
    rng = float(log.attrs.get("sonar_range_m", 0.0))
    fov = float(log.attrs.get("sonar_fov_rad", 0.0))
    if i < 0 or rng <= 0 or fov <= 0:
        return []
    east, north = float(log.array("sonar/east")[i]), float(log.array("sonar/north")[i])
    heading = float(log.array("sonar/heading")[i])
    w = sonar_wedge(east, north, heading, rng, fov, face=0.18, edge=0.6, lw=0.7)
    ax.add_patch(w)
    return [w]


def _remove(artists: list) -> None:
    for a in artists:
        if getattr(a, "axes", None) is not None:
            a.remove()
