"""High-level re-rendering: stills and day animations from a bake (paper section 5, Fig. 11).

No renders: every image is ``weights @ basis`` (eq. 4 / eq. 12), the weights from
:meth:`povsky.bake.bakedir.Bake.weights` (:func:`povsky.sky.weights.image_weights`), plus,
when the bake has a sun pass (:mod:`povsky.bake.sun`) and ``with_sun`` is on, the sun: each frame's
own direct-sun image times its beam colour, and the bounced light of the bake's key suns
weighted for the frame (:meth:`povsky.bake.bakedir.Bake.sun_weights`; :class:`SunLayer`).
The frames' parts, of a steerable bake or a key-time day alike, come from the one frame model
(:mod:`povsky.compose.frame`); this module streams them into stills, videos and frame files.
"""

from __future__ import annotations

import datetime as dt
import os
import time as _time
from pathlib import Path

import numpy as np

from povsky import progress as _progress
from povsky.bake.bakedir import Bake, refuse_own_file
from povsky.compose.compositor import NOISE_FLOOR, exposure_scales, render_uint8
from povsky.compose.falsecolor import Legend, auto_range, map_luminance, parse_range
from povsky.compose.frame import FrameParts, SunLayer, composite, frame_source, frame_weights
from povsky.compose.framefiles import frame_name, remove_stale_frames
from povsky.compose.label import ClockLabel, label_text
from povsky.compose.streams import frame_statistics, linear_frames
from povsky.compose.tonemap import ToneMapper
from povsky.compose.units import LUMINANCE_SCALE, absolute_metadata, luminance_cd
from povsky.compose.video import DEFAULT_PRESET, VideoWriter
from povsky.compose.whiteout import white_share
from povsky.daylight.frames import math_to_compass
from povsky.daylight.timeline import Timeline, TimelineFrame
from povsky.errors import ParameterError, PovskyError
from povsky.images import write_exr, write_png

__all__ = ["SunLayer", "clipped_share", "frame_weights", "still", "animate"]


def _sun_input(sun, b: float | None) -> tuple[np.ndarray, float, dt.datetime | None]:
    if isinstance(sun, TimelineFrame):
        return np.asarray(sun.sun, dtype=float), float(sun.b if b is None else b), sun.time
    v = np.asarray(sun, dtype=float).reshape(-1)
    if v.shape != (3,) or not np.all(np.isfinite(v)) or np.linalg.norm(v) == 0:
        raise PovskyError(f"the sun must be a math-frame 3-vector, got {sun!r}")
    return v / np.linalg.norm(v), 1.0 if b is None else float(b), None


def _frame_parts(bake, suns, b, lamps_gain, sky_colour: str, skies, with_sun: bool,
                 exact_sky: bool, beam) -> FrameParts:
    """What :func:`still` and :func:`animate` compose for frames ``suns``/``b``: the frame
    model's parts (:mod:`povsky.compose.frame`) of whichever basis the bake holds."""
    return frame_source(bake).frame_parts(suns, b, lamps_gain=lamps_gain,
                                          sky_colour=sky_colour, skies=skies,
                                          with_sun=with_sun, exact_sky=exact_sky, beam=beam)


def _linear_video(basis, w, H, W, scales, tm: ToneMapper, extras, legend, fdir,
                  frames_format: str, kinds):
    """Frames through linear composites (:func:`povsky.compose.streams.linear_frames`):
    each written as an absolute EXR when asked, then falsecoloured (``legend``) or tone
    mapped; yields ``(uint8 frame, FrameStats)`` as :func:`render_uint8` does."""
    from povsky.compose.compositor import FrameStats

    meta = absolute_metadata() | {"kinds": kinds}
    for i, img in linear_frames(basis, w, H, W, extras.callback):
        if fdir is not None and frames_format == "exr":
            write_exr(fdir / frame_name(i, "exr"), img * np.float32(LUMINANCE_SCALE),
                      meta | {"frame": i + 1}, half=False)
        neg = int(np.count_nonzero(img * np.float32(scales[i]) < -NOISE_FLOOR))
        if legend is not None:
            frame = legend.attach(map_luminance(luminance_cd(img), legend.lo, legend.hi,
                                                legend.lut))
        else:
            frame = tm(np.maximum(img, 0.0), float(scales[i]))
        yield frame, FrameStats(index=i, exposure=float(scales[i]), negative=neg)


def _frame_skies(sky_model, n: int):
    """Each frame's own sky (:func:`povsky.sky.anysky.parse_frame_skies`) or None."""
    if sky_model is None:
        return None
    from povsky.sky.anysky import parse_frame_skies

    try:
        return parse_frame_skies(sky_model, n)
    except PovskyError as exc:
        raise ParameterError("sky_model", str(exc)) from None


def clipped_share(frame: np.ndarray) -> float:
    """Share of the lit (not black) pixels of an 8-bit frame with a channel at 255."""
    top = np.asarray(frame).max(axis=-1)
    lit = np.count_nonzero(top)
    return float(np.count_nonzero(top == 255) / lit) if lit else 0.0


def _clip_warning(out: Path, ev: float, clipped: float, w, samples, tonemap: str, stat: str,
                  extras) -> str:
    """The warning for a fixed EV that whites out most of the lit pixels, with the EV the
    automatic exposure would take (the linear composite is in kcd/m^2: EV 0 already puts
    1000 cd/m^2 near white, so every EV above a few whites out a sunlit scene alike)."""
    auto = float(exposure_scales(w, samples, "frame", tonemap, 0.0, stat, extras.samples())[0])
    return (f"{out.name}: --exposure {ev:g} makes {100 * clipped:.0f} % of the lit pixels "
            f"white (EV 0 puts 1000 cd/m^2 near white); the automatic exposure here is EV "
            f"{np.log2(auto):.1f}: give --exposure auto or an EV near it")


def still(
    bake: Bake,
    sun: np.ndarray | TimelineFrame,
    b: float | None = None,
    *,
    out_path: str | os.PathLike,
    exposure: str | float = "frame",
    ev: float = 0.0,
    tonemap: str = "aces",
    lamps_gain: float = 1.0,
    time: dt.datetime | None = None,
    place: str | None = None,
    label: bool = False,
    stat: str = "logavg",
    with_sun: bool = True,
    exact_sky: bool = True,
    sky_colour: str = "none",
    exr_path: str | os.PathLike | None = None,
    falsecolor: bool = False,
    falsecolor_range=None,
    sky_model=None,
    beam: float | None = None,
) -> dict:
    """Re-render one image for a sun direction (math frame) or a :class:`TimelineFrame`.

    ``sky_model``: the frame's own sky ("cie:N" or a one-frame FrameSkies, e.g. a weather
    file's Perez sky); ``beam``: the sun's direct normal illuminance in klux (a weather
    file's; None: gensky's b E_n).

    ``with_sun``: add the bake's sun pass; ``exact_sky``: the exact sky where the camera sees
    it (:mod:`povsky.compose.exactsky`), when the bake has an escape pass.  ``sky_colour``:
    ``"none"`` (grey sky, white sun) or ``"preetham"`` (the sky's and the sun's colour,
    :mod:`povsky.sky.colour`, composed with per-channel weights from the same images).

    ``.exr``: linear (scene-referred, no exposure), half float, with metadata (time, place,
    sun azimuth/elevation, b, weights) and its units (kcd/m^2, ``luminance_scale`` 1000:
    :mod:`povsky.compose.units`).  ``.png``: exposed (``exposure``: ``"frame"``/
    ``"day"`` = automatic, or EV), tone mapped, sRGB; with ``label`` the clock is drawn;
    with ``falsecolor`` the PNG is the log-scale falsecolour of luminance in cd/m^2 with its
    legend (:mod:`povsky.compose.falsecolor`; ``falsecolor_range`` ``"LO,HI"`` cd/m^2).
    ``exr_path``: also the linear composite in cd/m^2 (float EXR, units in its header).
    Returns a summary dict.
    """
    out = Path(out_path)
    ext = out.suffix.lower()
    if ext not in (".png", ".exr"):
        raise PovskyError(f"{out}: a still must be .png or .exr")
    refuse_own_file(bake.path, out)
    fc_range = parse_range(falsecolor_range)
    if falsecolor and ext != ".png":
        raise ParameterError("falsecolor", f"draws a PNG: give -o NAME.png, not {out.name} "
                             "(the linear EXR is --exr)")
    if fc_range is not None and not falsecolor:
        raise ParameterError("falsecolor_range", "only with {falsecolor}", refs=("falsecolor",))
    exr_out = Path(exr_path) if exr_path is not None else None
    if exr_out is not None:
        if exr_out.suffix.lower() != ".exr":
            raise ParameterError("exr", f"expected a file name ending in .exr; got {exr_out}")
        refuse_own_file(bake.path, exr_out, "--exr")
    s, bval, t = _sun_input(sun, b)
    if not (0.0 <= bval <= 1.0):
        raise PovskyError(f"cloudiness b = {bval} is outside [0, 1] (1 = clear, 0 = overcast)")
    t = time if time is not None else t
    az, el = math_to_compass(s)
    t0 = _time.perf_counter()
    skies = _frame_skies(sky_model, 1)
    beams = None if beam is None else np.array([float(beam)])
    parts = _frame_parts(bake, s[None, :], np.array([bval]), lamps_gain, sky_colour, skies,
                         with_sun, exact_sky, beams)
    basis, w, extras = parts.basis, parts.weights, parts.extras
    residual, sky_fit = parts.residual, parts.sky_fit
    info = {
        "path": str(out), "time": t.isoformat(timespec="seconds") if t else None,
        "place": place, "azimuth": float(az), "elevation": float(el), "b": bval,
        "lamps_gain": float(lamps_gain), "weights": np.asarray(w[0], dtype=float).tolist(),
        "width": bake.width, "height": bake.height,
        "sun": parts.sun,
        "beam_colour": (np.asarray(parts.beam_colours[0], dtype=float).tolist()
                        if parts.sun else 0.0),
        "sun_normal_klux": (float(frame_source(bake).beam_colours(
            s[None, :], np.array([bval]), beam=beams)[0] * np.pi) if parts.sun else 0.0),
        "exact_sky": parts.exact_sky,
        "exact_sky_pixels": parts.exact_sky_pixels,
        **parts.info,
    }
    if sky_fit is not None:
        info["sky_model"] = skies.sky(0).name if skies.scales is None else "perez"
        info["sky_fit_error"] = {k: float(v[0]) for k, v in sky_fit.items()}
    if residual is not None:
        info["sky_colour"] = sky_colour
        info["sky_colour_residual"] = [float(v) for v in residual[0]]
    img = None
    if ext == ".exr" or exr_out is not None or falsecolor:
        img = composite(parts, 0).reshape(bake.height, bake.width, 3)
        info["negative"] = int(np.count_nonzero(img < -NOISE_FLOOR * max(
            float(np.percentile(img[::7, ::7], 99)), 1e-30)))
        meta = {k: v for k, v in info.items() if k not in ("path", "width", "height")}
        meta["kinds"] = bake.kinds
        if ext == ".exr":
            write_exr(out, img, meta | absolute_metadata(LUMINANCE_SCALE), half=False,
                      clean_stale=True)
        if exr_out is not None:
            write_exr(exr_out, img * np.float32(LUMINANCE_SCALE), meta | absolute_metadata(),
                      half=False, clean_stale=True)
            info["exr"] = str(exr_out)
    if falsecolor:
        lum = luminance_cd(img)
        lo, hi = fc_range or auto_range(lum)
        legend = Legend(bake.height, lo, hi)
        frame = map_luminance(lum, lo, hi, legend.lut)
        if label and t is not None:
            ClockLabel(bake.height, bake.width).draw(
                frame, label_text(t, show_date=True, place=place))
        write_png(out, legend.attach(frame))
        info.update(falsecolor=[lo, hi], units="cd/m^2")
    elif ext == ".png":
        samples = parts.samples()
        mode = "frame" if isinstance(exposure, str) and exposure.lower() in (
            "day", "auto", "auto-day") else exposure
        scales = exposure_scales(w, samples, mode, tonemap, ev, stat, extras.samples())
        frame, st = next(render_uint8(basis, w, bake.height, bake.width, scales, tonemap,
                                      extra=extras.callback))
        clipped = clipped_share(frame)  # before the (white) label
        if label and t is not None:
            ClockLabel(bake.height, bake.width).draw(
                frame, label_text(t, show_date=True, place=place))
        write_png(out, frame)
        info.update(exposure=float(scales[0]), tonemap=tonemap, negative=st.negative,
                    clipped=round(clipped, 4))
        if not isinstance(mode, str) and clipped > 0.5:
            _progress.emit(_progress.Event("warning", message=_clip_warning(
                out, float(mode), clipped, w, samples, tonemap, stat, extras)))
    info["seconds"] = _time.perf_counter() - t0
    return info


def animate(
    bake: Bake,
    timeline: Timeline,
    out_mp4: str | os.PathLike,
    fps: float = 24.0,
    exposure: str | float = "day",
    tonemap: str = "aces",
    lamps_gain: float = 1.0,
    frames_dir: str | os.PathLike | None = None,
    *,
    ev: float = 0.0,
    stat: str = "logavg",
    label: bool = True,
    show_date: bool = False,
    place: str | None = None,
    preset: str = DEFAULT_PRESET,
    crf: int = 20,
    chunk: int | None = None,
    with_sun: bool = True,
    exact_sky: bool = True,
    sky_colour: str = "none",
    frames_format: str = "png",
    falsecolor: bool = False,
    falsecolor_range=None,
    plot: bool = False,
    sky_model=None,
) -> dict:
    """Render a day video (MP4) from a bake and a :class:`Timeline`, streamed frame by frame.

    ``exposure``: ``"day"`` (one automatic exposure for the whole day, so it brightens and
    dims), ``"frame"`` (automatic per frame) or a fixed EV.  ``frames_dir``: also write
    numbered PNGs ``frame_00001.png`` (``frames_format="exr"``: each frame's linear composite
    in cd/m^2, ``frame_00001.exr``, :mod:`povsky.compose.units`).  ``falsecolor``: the video
    in log-scale falsecolour of luminance with one legend for all frames
    (:mod:`povsky.compose.falsecolor`).  ``plot``: ``VIDEO-illuminance.png`` beside the
    video, the frames' sun and sky illuminances (:mod:`povsky.compose.plot`; on by default
    in :func:`povsky.api.animate` and the command line).  A request
    over several days labels its frames with the date.  ``sky_colour`` as for
    :func:`still`.  Memory is bounded whatever the number of frames
    (:mod:`povsky.compose.streams`).  Each composed frame is a ``"frame"`` progress event
    (:mod:`povsky.progress`).  Returns frames, seconds, frames/s and the time spent
    composing, labelling, encoding, and that as one ``line``.
    """
    if frames_format not in ("png", "exr"):
        raise ParameterError("frames_format", f"expected png or exr; got {frames_format!r}")
    fc_range = parse_range(falsecolor_range)
    if fc_range is not None and not falsecolor:
        raise ParameterError("falsecolor_range", "only with {falsecolor}", refs=("falsecolor",))
    show_date = show_date or timeline.multi_day
    if len(timeline) == 0:
        raise PovskyError("the timeline has no frames")
    out = Path(out_mp4)
    if out.suffix.lower() != ".mp4":
        raise PovskyError(f"{out}: the video output must end in .mp4")
    refuse_own_file(bake.path, out)
    tm = ToneMapper(tonemap)
    fdir = Path(frames_dir) if frames_dir is not None else None
    if fdir is not None:
        refuse_own_file(bake.path, fdir, "--frames-dir")
        try:
            fdir.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ParameterError("frames_dir", f"cannot create {fdir}: {exc.strerror}") from None
    place = place if place is not None else timeline.place

    t_start = _time.perf_counter()
    skies = _frame_skies(sky_model, len(timeline))
    if skies is None:  # a weather file's day: its Perez skies (povsky.daylight.weathersky)
        skies = getattr(timeline, "skies", None)
    parts = _frame_parts(bake, timeline.suns, timeline.b, lamps_gain, sky_colour, skies,
                         with_sun, exact_sky, getattr(timeline, "beam", None))
    basis, w, extras = parts.basis, parts.weights, parts.extras
    residual, sky_fit = parts.residual, parts.sky_fit
    H, W = bake.height, bake.width
    auto = isinstance(exposure, str)
    stats = tops = None
    if auto or (falsecolor and fc_range is None):  # one chunked pass over the frames' samples
        stats, tops = frame_statistics(w, parts.samples(), extras.callback, H * W, stat)
    scales = exposure_scales(w, None, exposure, tonemap, ev, stat, statistic=stats)
    if not auto and not falsecolor:  # a fixed EV: say when it whites out the lit part
        share, sub = white_share(w, parts.samples(), extras.callback, H * W, scales,
                                 tm.x_white, stat)
        if share > 0.5:
            day = float(exposure_scales(sub, None, "day", tonemap, 0.0, stat, statistic=sub)[0])
            _progress.emit(_progress.Event("warning", message=(
                f"{out.name}: --exposure {float(exposure):g} makes up to {100 * share:.0f} % "
                f"of the lit pixels white (EV 0 puts 1000 cd/m^2 near white); auto-day here "
                f"is about EV {np.log2(day):.1f}: give --exposure auto-day or an EV near it")))
    legend = None
    if falsecolor:
        lo, hi = fc_range or auto_range(tops * LUMINANCE_SCALE)
        legend = Legend(H, lo, hi)
    t_weights = _time.perf_counter() - t_start

    clock = ClockLabel(H, W) if label else None
    texts = [label_text(t, show_date=show_date, place=place) for t in timeline.times]
    n_frames = len(timeline)
    t_comp = t_label = t_enc = t_png = 0.0
    negative = 0
    neg_frames = 0
    writer = VideoWriter(out, W + (legend.width if legend is not None else 0), H, fps,
                         preset=preset, crf=crf)
    linear = falsecolor or (fdir is not None and frames_format == "exr")
    if linear:
        gen = _linear_video(basis, w, H, W, scales, tm, extras, legend, fdir, frames_format,
                            bake.kinds)
    else:
        gen = render_uint8(basis, w, H, W, scales, tm, chunk=chunk,
                           extra=extras.callback)
    try:
        with writer:
            t = _time.perf_counter()
            for frame, st in gen:
                t1 = _time.perf_counter()
                t_comp += t1 - t
                if clock is not None:
                    clock.draw(frame[:, -W:] if legend is not None else frame,
                               texts[st.index])
                t2 = _time.perf_counter()
                writer.write(frame)
                t3 = _time.perf_counter()
                if fdir is not None and frames_format == "png":
                    write_png(fdir / frame_name(st.index, "png"), frame)
                t = _time.perf_counter()
                t_label += t2 - t1
                t_enc += t3 - t2
                t_png += t - t3
                negative += st.negative
                neg_frames += st.negative > 0
                _progress.emit(_progress.Event("frame", stage="compose", what=out.name,
                                               done=st.index + 1, total=n_frames))
            t4 = _time.perf_counter()
        t_enc += _time.perf_counter() - t4  # finishing the encode
    finally:
        gen.close()  # restores the BLAS thread count even when we stop early
    stale_note = (remove_stale_frames(fdir, n_frames, frames_format) if fdir is not None
                  else None)
    plot_file = None
    if plot:
        from povsky.compose.plot import illuminance_plot, plot_path
        from povsky.compose.units import frame_illuminances, weather_illuminances

        plot_file = plot_path(out)
        refuse_own_file(bake.path, plot_file)
        lux = (weather_illuminances(timeline) if getattr(timeline, "weather", None) is not None
               else frame_illuminances(bake, timeline.suns, timeline.b))
        illuminance_plot(plot_file, timeline.times, lux,
                         step_minutes=timeline.step_minutes, title=timeline.describe(),
                         multi_day=timeline.multi_day)
    seconds = _time.perf_counter() - t_start
    n = len(timeline)
    summary = {
        "out": str(out), "frames": n, "seconds": round(seconds, 3),
        "fps_rendered": round(n / seconds, 1) if seconds > 0 else None,
        "fps_video": fps, "width": W, "height": H, "tonemap": tonemap,
        "exposure": exposure if isinstance(exposure, str) else float(exposure),
        "exposure_min": float(scales.min()), "exposure_max": float(scales.max()),
        "negative_values": int(negative), "negative_frames": int(neg_frames),
        "timings": {"weights_exposure": round(t_weights, 4), "compose_tonemap": round(t_comp, 4),
                    "label": round(t_label, 4), "encode": round(t_enc, 4),
                    "png": round(t_png, 4)},
        "frames_dir": str(fdir) if fdir is not None else None,
        "sun": parts.sun,
        "exact_sky": parts.exact_sky,
        "basis": frame_source(bake).name,
        "sky_colour": sky_colour,
        "sky_colour_residual_max": ([float(v) for v in residual.max(axis=0)]
                                    if residual is not None else None),
        "sky_fit_error_max": ({k: float(v.max()) for k, v in sky_fit.items()}
                              if sky_fit is not None else None),
        "notes": [*timeline.notes, *([writer.size_note] if writer.size_note else []),
                  *([stale_note] if stale_note else [])],
        "first": timeline.times[0].isoformat(timespec="minutes"),
        "last": timeline.times[-1].isoformat(timespec="minutes"),
        "days": len(timeline.days) or 1,
        "labels": [texts[0], texts[-1]] if clock is not None else None,
        "frames_format": frames_format if fdir is not None else None,
        "falsecolor": [legend.lo, legend.hi] if legend is not None else None,
        "plot": str(plot_file) if plot_file is not None else None,
    }
    span = (f"{summary['first'][:16].replace('T', ' ')} to "
            f"{summary['last'][:16].replace('T', ' ')}" if timeline.multi_day
            else f"{summary['first'][11:16]}-{summary['last'][11:16]}")
    summary["line"] = (
        f"{out}: {n} frames {W}x{H} ({span}) in "
        f"{seconds:.2f} s = {n / seconds:.1f} frames/s (compose+tonemap {t_comp:.2f} s, "
        f"label {t_label:.2f} s, encode {t_enc:.2f} s"
        + (f", png {t_png:.2f} s" if fdir is not None else "") + ")"
    )
    return summary
