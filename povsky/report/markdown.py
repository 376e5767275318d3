"""``report.md``: the report's summary table first, then the details."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from povsky.report.options import SWEEP_AZIMUTH_STEP
from povsky.sky.stability import NOISE_FLOOR, SWEEP_ELEVATIONS


def fmt_e(v: object, fmt: str = ".2e") -> str:
    return "–" if v is None else format(float(v), fmt)


def _s(v: object) -> str:
    if v is None:
        return "–"
    v = float(v)
    return f"{v:.3g}" if v < 100 else f"{v:.0f}"


def _worst_sun(row: dict) -> str:
    """``el, az, b`` of the most negative composite, or a note that none is negative."""
    ws = row["worst_sun"]
    if row["negativity"]["n_negative"] == 0:
        return "no negative pixel"
    return "–" if ws is None else f"{ws['elevation']:g}, {ws['azimuth']:g}, {ws['b']:g}"


def negativity_table(entries: list[dict], detailed: bool) -> list[str]:
    """Markdown table of composite negativity and sky visibility per bake; ``detailed`` adds
    the bake, the noise ratio and the basis level (stability.md)."""
    columns: list[tuple[str, str, Callable[[dict], str]]] = [
        ("order", "---:", lambda s: str(s["order"])),
        ("quality", "---", lambda s: str(s["quality"])),
        ("min relative", "---:", lambda s: fmt_e(s["negativity"]["min_relative"])),
        ("depth / floor", "---:", lambda s: fmt_e(s["min_relative_over_floor"], ".2f")),
        ("pixels below floor", "---:", lambda s: fmt_e(s["negativity"]["share_below_floor"])),
        ("worst sun (el, az, b)", "---", _worst_sun),
        ("sky visibility", "---:", lambda s: fmt_e(s["sky_visibility"], ".3g")),
    ]
    if detailed:
        columns.insert(0, ("bake", "---", lambda s: Path(s["bake"]).name))
        columns.insert(5, ("noise ratio / half eps", "---:",
                           lambda s: fmt_e(s["min_noise_ratio_over_half_eps"], ".2f")))
        columns.append(("basis level", "---:", lambda s: fmt_e(s["basis_level"], ".3g")))
    return ["| " + " | ".join(c[0] for c in columns) + " |",
            "|" + "|".join(c[1] for c in columns) + "|",
            *("| " + " | ".join(c[2](s) for c in columns) + " |" for s in entries)]


#: The sun's error rows of report.md: label and JSON key prefix (``<prefix>_rel_rms``).
SUN_ROWS = (
    ("linearity, sky + sun", "sun_linearity"),
    ("sun: bounced-light interpolation", "sun_interp"),
    ("sky fit, with the sun", "sun_sky_fit"),
    ("sky fit, without the sun (sky only)", "sun_sky_fit_sky_only"),
    ("noise, with the sun", "sun_noise"),
    ("total, with the sun", "sun_total"),
    ("total, with the sun and the exact sky seen", "sun_total_exact_sky"),
)


def by_sun_table(report: dict, cases: list[dict], suns, best: str, value: str,
                 bracket: str) -> list[str]:
    """Order x sun table of the clear-sky cases at quality ``best``: ``<value>_rel_rms``
    with ``<bracket>_rel_rms`` in brackets ("–" where a case is missing)."""
    suns = list(suns)
    heads = [f"({report['suns'][i]['azimuth']:g}, {report['suns'][i]['elevation']:g})"
             for i in suns]
    lines = ["| order | " + " | ".join(heads) + " |", "|---:|" + "---:|" * len(heads)]
    for order in report["orders"]:
        cells = []
        for i in suns:
            c = next((x for x in cases if x["order"] == order and x["sun"] == i
                      and x["quality"] == best and x["sky"] == "clear"), None)
            cells.append("–" if c is None else f"{fmt_e(c[value + '_rel_rms'])} "
                                               f"({fmt_e(c[bracket + '_rel_rms'])})")
        lines.append(f"| {order} | " + " | ".join(cells) + " |")
    return lines


def sun_section(report: dict) -> list[str]:
    """report.md's rows with the sun (:mod:`povsky.report.sun`): errors, by sun, time."""
    sun = report["sun"]
    best = report["best_quality"]
    rows = [r for r in report["rows"] if r.get("sun_cases")]
    skies = ", ".join(f"{s['sky']} (b = {s['b']:g})" for s in sun["skies"])
    lines = ["", "## With the sun (mean over the lit cases; relative RMS)", ""]
    if not rows:
        return lines + ["No report sun is above the horizon: no beam, no sun rows.", ""] \
            + day_section(report)
    spacing = sun["key_spacing_deg"]
    lines += [
        f"A frame's composite with the sun: sky + C D(s) + C sum_j w_j (T_j - B_j) (direct "
        f"sun of the frame, bounced light interpolated between key suns; C = b E_n / pi, "
        f"{sun['model']}). Lit cases: the suns above the horizon x the skies with a beam, "
        f"{skies}; the overcast sky (b = 0) has no beam, its rows are the sky-only ones "
        f"above. Bounced-light keys {spacing / 2:g} deg of arc before and after each sun on "
        f"its elevation circle (key spacing {spacing:g} deg), interpolated at the sun: the "
        f"midpoint, the worst place. Ground truth: direct renders of the exact sky + sun at "
        f"**{best}**.",
        "",
        "| error source | " + " | ".join(f"N={r['order']} {r['quality']}" for r in rows)
        + " |",
        "|---|" + "---:|" * len(rows),
    ]
    for label, key in SUN_ROWS:
        cells = ["ref" if key == "sun_noise" and r["quality"] == best
                 else fmt_e(r[f"{key}_rel_rms"]) for r in rows]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    lines += [
        "| total worst, with the sun | " + " | ".join(fmt_e(r["sun_total_rel_rms_max"])
                                                    for r in rows) + " |",
        "| total PSNR dB, with the sun | " + " | ".join(fmt_e(r["sun_total_psnr_db"], ".1f")
                                                      for r in rows) + " |",
        "",
        "* **linearity, sky + sun**: composite with the bounced light rendered at the sun "
        "itself, sky + C (D + T(s) - B(s)), vs a direct render of the same polynomial sky and "
        "the sun, same quality. **bounced-light interpolation**: C (interpolated bounced "
        "light - bounced light rendered at the sun), relative to the ground truth. **sky "
        "fit**: direct poly:N vs direct exact sky, same quality, with the sun's beam in both "
        "and without it (the sky-only sky fit of the same cases). **noise**: direct exact "
        f"sky + sun at the quality vs at {best}. **total**: composite with the sun vs the "
        "ground truth.",
        "",
        f"### By sun, with the sun (clear sky, {best}; total relative RMS, bounced-light "
        "interpolation in brackets)",
        "",
    ]
    lines += by_sun_table(report, report["sun_cases"], sun["lit_suns"], best,
                          "sun_total", "sun_interp")
    return lines + day_section(report)


def day_section(report: dict) -> list[str]:
    """report.md's planned day (:mod:`povsky.report.day`): what ``animate`` runs, measured."""
    day = report.get("day")
    lines = ["", "### Time with the sun: the planned day, as `povsky animate` runs it", ""]
    if not day or not day["variants"]:
        return lines + ["No planned day was measured.", ""]
    req = day["request"]
    best = report["best_quality"]
    F = day["frames"]
    d = day["default_variant"]
    extra = sorted({int(f) for v in day["variants"] for f in v["extrapolated"]})
    where = req["place"] or f"{req['lat']:g}, {req['lon']:g}"
    lines += [
        f"A clear day (b = 1) at {where} ({req['lat']:g}, {req['lon']:g}, {req['tz']}) on "
        f"{req['date']}: {F} frames {day['first'][11:16]}-{day['last'][11:16]} every "
        f"{req['step']:.4g} min, planned, baked and composed for each order x quality "
        f"exactly as `povsky animate --order N --quality Q` does (the default is order "
        f"{d['order']}, {d['quality']}: **bold**): the plan's own sky images and bounced-light "
        "keys (pilot included), its batching, the sun pass, and the composite with the exact "
        f"sky seen, in colour ({day['sky_colour']}). A day key times serve (one day with "
        "the sun, clear sky: `animate`'s default basis, `docs/keytimes.md`) is planned as key "
        "times, which have no order: one row per quality, its key times counted as "
        f"bounced-light keys. {len(day['checked'])} frames of the day "
        "(the sun up, first and last included) are compared with direct renders of the exact "
        "sky + sun at the same size, quality and cores.",
        "",
        "| order | quality | basis | sky images | bounced-light keys | direct-sun frames "
        "| radiosity renders | plan s | bake s | compose s | povsky s | direct s/frame "
        f"| {F} direct s | {F}-frame speed-up "
        + "".join(f"| {f}-frame speed-up " for f in extra)
        + "| error mean | error max |",
        "|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
        + "---:|" * len(extra) + "---:|---:|",
    ]
    for v in day["variants"]:
        b = "**" if v["default"] else ""
        ex = "".join(f"| {_s(v['extrapolated'][str(f)]['speedup'])}x* "
                     if str(f) in v["extrapolated"] else f"| {_s(v['speedup'])}x "
                     for f in extra)
        lines.append(
            f"| {b}{v['order']}{b} | {b}{v['quality']}{b} | {v.get('basis', 'steerable')} "
            f"| {v['sky_images']} "
            f"| {v['sun_keys']} | {v['sun_direct_frames']} | {v['radiosity_renders']} "
            f"| {_s(v['plan_seconds'])} | {_s(v['bake_seconds'])} "
            f"| {_s(v['compose_seconds'])} | {_s(v['povsky_seconds'])} "
            f"| {_s(v['direct_seconds_per_frame'])} | {_s(v['direct_seconds'])}* "
            f"| {b}{_s(v['speedup'])}x{b} {ex}| {b}{fmt_e(v['rel_rms'])}{b} "
            f"| {fmt_e(v['rel_rms_max'])} |")
    reused = [v for v in day["variants"] if v["timings_reused"]]
    lines += [
        "",
        "* **Measured** in wall seconds on this machine "
        f"({report['machine']['jobs']} povray jobs): **plan s** (probe, sky pilot, sun "
        "pilot), **bake s** (every planned image, the escape pass, the constant layer, the "
        "sun pass: direct-sun frames and bounced-light keys), **compose s** (animate's "
        "weights, day exposure, composing and tone mapping of all frames; the clock label and "
        "the video encoder are not included), **direct s/frame** (the checked frames rendered "
        f"directly, {day['direct_frames_per_process']} per povray process at most, spread "
        "over the cores, wall seconds / frames). **povsky s** = plan + bake + compose.",
        f"* **Extrapolated** (*): {F} direct s = {F} x direct s/frame; a day of another frame "
        "count = the measured fixed part (plan + bake - direct-sun frames) + frames x "
        "(direct-sun s/frame + compose s/frame); the direct-sun frames' share of the sun "
        "pass is their share of its render seconds (an overestimate: conservative).",
        "* **error**: relative RMS of the composite vs the direct render of the same frame "
        "at the same quality (mean and worst of the checked frames; per frame in `day.csv`).",
    ]
    if reused:
        lines.append(f"* {len(reused)} of {len(day['variants'])} days were measured in an "
                     "earlier run of this report (the same images, reused; `timings.json` "
                     "in each day's bake directory).")
    lines += ["", "Per extra frame (the sun pass + composing) against a direct frame:", "",
              "| order | quality | s per extra frame | direct s/frame | fixed s |",
              "|---:|---|---:|---:|---:|"]
    for v in day["variants"]:
        lines.append(f"| {v['order']} | {v['quality']} "
                     f"| {fmt_e(v['seconds_per_extra_frame'], '.3f')} "
                     f"| {fmt_e(v['direct_seconds_per_frame'], '.3f')} "
                     f"| {_s(v['fixed_seconds'])} |")
    lines += ["", f"`error_vs_time.png`: each planned day's error against the direct renders "
              f"at {best} (the ground truth) vs its povsky seconds, the default ringed in red; "
              f"the direct renders' {F}-frame seconds as stars. The sky-only sweep's figure is "
              "`error_vs_time_sky.png`.", ""]
    return lines


def format_report_md(report: dict) -> str:
    """``report.md``: the summary table first, then the details."""
    m = report["machine"]
    w, h = report["size"]
    best = report["best_quality"]
    frames = report["day_frames"]
    pb = report["partly_cloudy_b"]
    suns = ", ".join(f"({s['azimuth']:g}, {s['elevation']:g})" for s in report["suns"])
    lines = [
        f"# povsky report: {Path(report['scene']).name}",
        "",
        f"{w}x{h}, sky {report['sky_model']} (fit {report['fit']}), suns (azimuth, elevation) "
        f"{suns}; skies clear (b = 1), partly cloudy (b = {pb:g}), overcast (b = 0). "
        f"Ground truth: direct renders of the exact sky at **{best}**.",
        "",
        f"Machine: {m['platform']}, {m['cpu_count']} CPUs, {m['jobs']} povray jobs, POV-Ray "
        f"{m['povray_version']}, povsky {m['povsky_version']}. Date: {report['date']}.",
        "",
        "## Summary (mean over suns x skies; relative RMS)",
        "",
        f"| order | quality | images | bake s | linearity | sky fit | noise | total | "
        f"total worst | PSNR dB | ms/frame | direct s | {frames}-frame speed-up |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        noise = "ref" if r["quality"] == best else fmt_e(r["noise_rel_rms"])
        lines.append(
            f"| {r['order']} | {r['quality']} | {r['images']} | {_s(r['bake_render_seconds'])} "
            f"| {fmt_e(r['linearity_rel_rms'])} | {fmt_e(r['sky_fit_rel_rms'])} | {noise} "
            f"| {fmt_e(r['total_rel_rms'])} | {fmt_e(r['total_rel_rms_max'])} "
            f"| {fmt_e(r['total_psnr_db'], '.1f')} "
            f"| {fmt_e(r['compose_seconds_per_frame'] * 1e3, '.2f')}"
            f" | {_s(r['direct_seconds'])} | {_s(r['day_speedup'])}x |")
    lines += [
        "",
        "* **linearity**: composite vs a direct render of the same polynomial sky (poly:N), "
        "same quality. **sky fit**: direct poly:N vs direct exact sky, same quality. "
        f"**noise**: direct exact sky at the quality vs at {best} (ref = the reference itself): "
        "radiosity noise and bias of the preset (fewer samples and bounces), a lower bound "
        f"since {best} has its own. "
        f"**total**: composite vs direct exact sky at {best}; worst = the largest case.",
        "* **bake s**: sum of the basis images' render seconds (single-threaded povray "
        "processes, run in parallel). **direct s**: mean render seconds of one exact direct "
        f"render. **{frames}-frame speed-up**: ({frames} direct renders) / (bake + basis load + "
        f"{frames} composed frames) at that quality; above 1 the bake wins.",
    ]
    if "sun" in report:
        lines += ["* This summary and every section after *With the sun* are the sky-only "
                  "composites (the paper's); *With the sun* adds the sun's beam and the light "
                  "it bounces.", *sun_section(report)]
    lines += [
        "",
        "## By sky (relative RMS, mean over suns)",
        "",
        "| order | quality | clear: sky fit | clear: total | partly: sky fit | partly: total "
        "| overcast: linearity | overcast: total |",
        "|---:|---|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {fmt_e(r['clear_sky_fit_rel_rms'])} "
            f"| {fmt_e(r['clear_total_rel_rms'])} | {fmt_e(r['partly_sky_fit_rel_rms'])} "
            f"| {fmt_e(r['partly_total_rel_rms'])} | {fmt_e(r['overcast_linearity_rel_rms'])} "
            f"| {fmt_e(r['overcast_total_rel_rms'])} |")
    lines += [
        "",
        f"## By sun (clear sky, {best}; total relative RMS, sky fit in brackets)",
        "",
    ]
    lines += by_sun_table(report, report["cases"], range(len(report["suns"])), best, "total",
                          "sky_fit")
    lines += [
        "",
        "## Overcast: the paper's v0 fit vs the exact overcast image (relative RMS)",
        "",
        "v0 composite (overcast sky fitted inside the steerable basis, section 4.4) against "
        "the composite with the extra overcast image, from the same basis images, and both "
        "against the direct exact render at the same quality.",
        "",
        f"| order | quality | sky misfit of v0 | v0 vs image, b=0 | v0 vs image, b={pb:g} "
        f"| v0 vs direct, b=0 | image vs direct, b=0 | v0 vs direct, b={pb:g} "
        f"| image vs direct, b={pb:g} |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {fmt_e(r['overcast_fit_sky_rel_rms'])} "
            f"| {fmt_e(r['overcast_fit_overcast_rel_rms'])} "
            f"| {fmt_e(r['overcast_fit_partly_rel_rms'])} "
            f"| {fmt_e(r['overcast_fit_vs_direct_overcast_rel_rms'])} "
            f"| {fmt_e(r['overcast_image_vs_direct_overcast_rel_rms'])} "
            f"| {fmt_e(r['overcast_fit_vs_direct_partly_rel_rms'])} "
            f"| {fmt_e(r['overcast_image_vs_direct_partly_rel_rms'])} |")
    lines += [
        "",
        "## Time",
        "",
        f"| order | quality | bake s (renders) | bake wall s (this run) | rendered / reused "
        f"| load s | ms/frame | {frames}-frame povsky s | {frames} direct s |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in report["rows"]:
        lines.append(
            f"| {r['order']} | {r['quality']} | {_s(r['bake_render_seconds'])} "
            f"| {_s(r['bake_wall_seconds']) if r['bake_rendered'] else 'all reused'} "
            f"| {r['bake_rendered']} / {r['bake_reused']} "
            f"| {fmt_e(r['basis_load_seconds'], '.3f')} "
            f"| {fmt_e(r['compose_seconds_per_frame'] * 1e3, '.2f')} "
            f"| {_s(r['day_povsky_seconds'])} | {_s(r['day_direct_seconds'])} |")
    lines += [
        "",
        "## Negative composites and sky visibility (real basis images)",
        "",
        f"Sun sweep: elevations {', '.join(f'{e:g}' for e in SWEEP_ELEVATIONS)} x azimuth "
        f"every {SWEEP_AZIMUTH_STEP:g} deg x b in {{0, 0.5, 1}}. Depth = most negative pixel "
        f"/ frame level, in units of the half-float floor {NOISE_FLOOR:g} (> 1: deeper than "
        "half-float noise).",
        "",
        *negativity_table(report["scene_stability"], detailed=False),
    ]
    notes = sorted({n for s in report["scene_stability"] for n in s["notes"]})
    lines += [f"* note: {n}" for n in notes]
    rendered = report["renders"]["rendered_total"]
    lines += [
        "",
        "## Files",
        "",
        "`report.json` (every figure; keys `<source>_<metric>`), `report.csv` (this summary), "
        "`cases.csv` (every comparison), `error_vs_time.png`, "
        + ", ".join(f"`{v}`" for k, v in report["figures"].items() if k != "error_vs_time")
        + f". Bakes and direct renders: `bakes/<quality>/` ({report['bake_layout']}). "
        f"This run rendered {rendered} images and took {report['wall_seconds']:.0f} s.",
        "",
    ]
    return "\n".join(lines)
