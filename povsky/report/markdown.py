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
    frames = report["day_frames"]
    rows = [r for r in report["rows"] if r.get("sun_cases")]
    skies = ", ".join(f"{s['sky']} (b = {s['b']:g})" for s in sun["skies"])
    lines = ["", "## With the sun (mean over the lit cases; relative RMS)", ""]
    if not rows:
        return lines + ["No report sun is above the horizon: no beam, no sun rows.", ""]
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
    lines += [
        "",
        "### Time with the sun",
        "",
        f"| order | quality | sun renders | sun render s | direct sun s/frame | day keys "
        f"| keys s | ms/frame | {frames}-frame povsky s | direct s (sky + sun) "
        f"| {frames} direct s | {frames}-frame speed-up |",
        "|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for r in rows:
        lines.append(
            f"| {r['order']} | {r['quality']} | {r['sun_renders']} "
            f"| {_s(r['sun_render_seconds'])} | {fmt_e(r['sun_direct_seconds_per_frame'], '.3f')} "
            f"| {r['sun_day_keys']} | {_s(r['sun_day_key_seconds'])} "
            f"| {fmt_e(r['sun_compose_seconds_per_frame'] * 1e3, '.2f')} "
            f"| {_s(r['sun_day_povsky_seconds'])} | {_s(r['sun_exact_direct_seconds'])} "
            f"| {_s(r['sun_day_direct_seconds'])} | {_s(r['sun_day_speedup'])}x |")
    lines += [
        "",
        "* **sun renders**: the report's own sun images of the quality (direct sun, bounced "
        "light at the keys and at the sun) and their summed render seconds. **direct sun "
        "s/frame**: one direct-sun render's record seconds (radiosity off, several per povray "
        f"process), paid once per frame. **day keys**: the bounced-light keys a bake spaces "
        f"{spacing:g} deg apart along the {frames}-frame day, each one sun-total and one "
        "sun-bare render (**keys s**). **ms/frame**: weights @ [basis; keys] plus the "
        f"frame's direct-sun image. **{frames}-frame povsky s**: sky bake + day keys + basis "
        f"load + {frames} x (direct sun + composing). **direct s**: one direct render of the "
        "exact sky + sun.",
    ]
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
