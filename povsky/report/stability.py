"""``povsky report --stability``: steering stability tables and a scene's composite negativity.

The numbers come from :mod:`povsky.sky.stability` (pure); this module bakes or loads the
scene's bases, sweeps their composites, and writes ``stability.json`` and ``stability.md``.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from povsky import atomic
from povsky.bake.bakedir import Bake, load_bake
from povsky.bake.execute import bake
from povsky.pov.runner import JobRunner
from povsky.report.common import json_ready, machine_info, now_text, quality_options, step_log
from povsky.report.markdown import fmt_e, negativity_table
from povsky.report.options import SWEEP_AZIMUTH_STEP, SWEEP_BS, Log, ReportOptions, negativity_sweep
from povsky.sky.stability import (
    HALF_EPS,
    HALF_MIN_NORMAL,
    NOISE_FLOOR,
    SWEEP_ELEVATIONS,
    VISIBILITY_WARN,
    composite_negativity,
    sky_visibility,
    stability_report,
)

__all__ = ["format_stability", "format_stability_md", "run_stability", "scene_stability"]


def scene_stability(bake_: Bake, basis: np.ndarray | None = None) -> dict:
    """Negative composites of the real basis over :func:`negativity_sweep`, and
    :func:`povsky.sky.stability.sky_visibility`.

    Composed sky-only (lamps gain 0).  ``min_relative_over_floor`` is how deep the most
    negative pixel goes in units of the half-float floor (``max(0, -min_relative) /
    NOISE_FLOOR``: 0 when no pixel is negative, above 1 deeper than half-float noise
    explains); ``min_noise_ratio_over_half_eps`` likewise for :func:`composite_negativity`'s
    ``min_noise_ratio`` and ``HALF_EPS``.  ``worst_sun`` is the sweep frame of
    ``min_relative`` (the darkest pixel relative to its frame when none is negative).  A
    planned (key-sun) bake is swept only over the frames it represents (its coverage).
    """
    basis = bake_.load_basis() if basis is None else basis
    suns, bs, labels = negativity_sweep()
    covered = len(labels)
    if getattr(bake_, "planned", False):  # a key-sun bake: only the frames it represents
        ok = np.asarray(bake_.coverage(suns, bs)["ok"], dtype=bool)
        suns, bs = suns[ok], bs[ok]
        labels = [x for x, keep in zip(labels, ok, strict=True) if keep]
        covered = len(labels)
    weights = (bake_.weights(suns, bs, lamps_gain=0.0) if covered
               else np.zeros((0, bake_.n_images)))
    neg = composite_negativity(basis, weights)
    worst = labels[neg["worst_frame"]] if neg["worst_frame"] >= 0 else None
    spec = bake_.spec
    visibility = sky_visibility(basis, spec)
    level = sky_visibility(basis[: spec.n_sky_images])
    notes = []
    if visibility < VISIBILITY_WARN:
        notes.append(f"the scene barely sees the sky (visibility {visibility:.2g} < "
                     f"{VISIBILITY_WARN:g})")
    if level < 100 * HALF_MIN_NORMAL:
        notes.append(f"mean basis level {level:.2g} is near the half-float subnormal range")
    return {
        "negativity": neg,
        "worst_sun": None if worst is None else {"elevation": worst[0], "azimuth": worst[1],
                                                 "b": worst[2]},
        "min_relative_over_floor": max(0.0, -neg["min_relative"]) / NOISE_FLOOR,
        "min_noise_ratio_over_half_eps": max(0.0, -neg["min_noise_ratio"]) / HALF_EPS,
        "sweep": {"elevations": list(SWEEP_ELEVATIONS), "azimuth_step": SWEEP_AZIMUTH_STEP,
                  "b": list(SWEEP_BS), "frames": covered},
        "sky_visibility": visibility,
        "basis_level": level,
        "notes": notes,
    }



def run_stability(out: Path, orders: Sequence[int] = range(1, 7), scene: Path | None = None,
                  options: ReportOptions | None = None, runner: JobRunner | None = None,
                  log: Log | None = None, poor_order: int = 5) -> dict:
    """``povsky report --stability``: write ``stability.json`` and ``stability.md`` in ``out``.

    Always: :func:`povsky.sky.stability.stability_report` for ``orders`` (table, sun sweeps,
    poor set of order ``poor_order``, nearly invisible sky) and its text
    (:func:`format_stability`).  With ``scene``: a bake directory (or its
    ``manifest.json``) is used as it is; a ``.pov`` scene is baked (reusing finished images,
    ``options.orders`` x ``options.qualities``, in ``<out>/bakes/<quality>/``), and for every
    bake :func:`scene_stability` (negative composites over the sun sweep, sky visibility).
    """
    out = Path(out).absolute()
    quiet = options.base.quiet if options else False
    log = log or step_log(quiet)
    start = time.perf_counter()
    orders = list(orders)
    log(f"steering stability for orders {','.join(map(str, orders))}")
    steering = stability_report(orders=orders, poor_order=poor_order)
    text = format_stability(steering["table"], steering["sweeps"])
    scene_rows: list[dict] = []
    if scene is not None:
        scene = Path(scene)
        if scene.is_dir() or scene.name == "manifest.json":
            bake_ = load_bake(scene)
            log(f"composite negativity over the sun sweep: {scene}")
            scene_rows.append({"bake": str(bake_.path),
                               "order": bake_.sky.get("order"),
                               "quality": bake_.manifest.get("render", {}).get("quality")}
                              | scene_stability(bake_))
        else:
            options = options or ReportOptions()
            for quality in options.qualities:
                for order in options.orders:
                    bake_options = quality_options(options, out, quality, order)
                    log(f"bake {quality} order {order}")
                    result = bake(scene, bake_options, runner)
                    log(result.summary())
                    bake_ = load_bake(result.directory)
                    log(f"composite negativity over the sun sweep: {quality} order {order}")
                    scene_rows.append({"bake": str(result.directory), "order": order,
                                       "quality": quality} | scene_stability(bake_))
                    del bake_
    data = json_ready({
        "format": 1,
        "date": now_text(),
        "machine": machine_info(options.base.jobs if options else None),
        "orders": orders,
        "scene": None if scene is None else str(Path(scene).resolve()),
        **steering,
        "scene_stability": scene_rows,
        "text": text,
        "wall_seconds": time.perf_counter() - start,
    })
    atomic.write_json(out / "stability.json", data)
    atomic.write_text(out / "stability.md", format_stability_md(data))
    log(f"wrote {out / 'stability.md'}")
    return data


def format_stability_md(data: dict) -> str:
    """``stability.md``: the steering table and sweeps as text, and the scene's negativity."""
    m = data["machine"]
    lines = [
        "# povsky report --stability",
        "",
        f"Machine: {m['platform']}, {m['cpu_count']} CPUs. Date: {data['date']}.",
        "",
        "```",
        data["text"],
        "```",
        "",
    ]
    poor = data["poor_set"]
    lines += [f"Poor direction sets (order {poor['order']}, {poor['kind']}):", ""]
    for c in poor["cases"]:
        state = ("rank deficient" if c["rank_deficient"] else
                 f"condition {fmt_e(c['condition_number'])}, noise gain above the horizon "
                 f"{fmt_e(c['noise_gain_above_horizon'])}, weights finite: {c['weights_finite']}")
        lines.append(f"* above {c['min_elevation_deg']:g} deg: {state}")
    inv = data["invisible_sky"]
    lines += ["", f"Nearly invisible sky (basis x {inv['scale']:g}): float32 error ratio "
                  f"{inv['float32_error_ratio']:.3g}, detected by level: "
                  f"{inv['detected_by_level']}.", ""]
    if data["scene_stability"]:
        lines += [
            "## The scene's basis images",
            "",
            *negativity_table(data["scene_stability"], detailed=True),
        ]
        lines += [f"* note: {n}" for s in data["scene_stability"] for n in s["notes"]]
        lines += [
            "",
            f"Depth = -(most negative pixel / frame level) / {NOISE_FLOOR:g} (the half-float "
            f"floor): up to ~1 is half-float noise. Noise ratio = -min(composite / "
            f"sum|w_k||B_k|) / {HALF_EPS:.3g}.",
            "",
        ]
    return "\n".join(lines)


def _g(v, fmt: str = ".4g") -> str:
    return "-" if v is None else format(v, fmt)


def format_stability(table: Sequence[dict], sweeps: Sequence[dict] | dict | None = None) -> str:
    """A readable text table of :func:`stability_table` rows and :func:`sun_sweep` results."""
    head = (f"{'set':<18}{'N':>3}{'K':>4}{'cond':>10}{'G up':>10}{'G sph':>10}{'P min':>8}"
            f"{'|a| up':>10}{'|a| sph':>10}{'a min':>10}{'resid':>10}  flags")
    lines = ["Steering stability (G = max sum|alpha|, |a| = max |alpha_i|)", head,
             "-" * len(head)]
    for r in table:
        flag = "STIFF" if r.get("stiff") else ""
        if r.get("error"):
            flag = "RANK DEFICIENT"
        lines.append(
            f"{str(r['directions']):<18}{r['order']:>3}{r['n_images']:>4}"
            f"{_g(r['condition_number']):>10}{_g(r['noise_gain_above_horizon']):>10}"
            f"{_g(r['noise_gain_sphere']):>10}{_g(r['polynomial_min'], '.3f'):>8}"
            f"{_g(r['max_weight_above_horizon']):>10}{_g(r['max_weight_sphere']):>10}"
            f"{_g(r['min_weight_above_horizon']):>10}{_g(r['max_residual'], '.1e'):>10}  {flag}"
        )
    if sweeps is None:
        return "\n".join(lines)
    if isinstance(sweeps, dict):
        sweeps = [sweeps]
    for sw in sweeps:
        bd = sw["basis_direction_suns"]
        lines += [
            "",
            f"Sun sweep {sw.get('label') or ''} (order {sw['order']}, {sw['n_sky_images']} sky "
            f"images, overcast image {'yes' if sw['overcast_image'] else 'no'}): finite "
            f"{'yes' if sw['all_finite'] else 'NO'}, alpha within G "
            f"{'yes' if sw['alpha_within_bound'] else 'NO'}, weights within bound "
            f"{'yes' if sw['weights_within_bound'] else 'NO'}; sun at a basis direction: "
            f"|alpha - e_j| <= {bd['max_deviation']:.1e}",
            f"  {'elev':>6}{'b':>5}{'sum|a|':>9}{'max|a|':>9}{'min a':>9}{'G':>8}"
            f"{'clear':>9}{'overc':>8}{'sum|w|':>9}{'max|w|':>9}{'min w':>9}{'w/bnd':>7}",
        ]
        for r in sw["rows"]:
            ok = "" if (r["all_finite"] and r["alpha_within_bound"]
                        and r["weight_within_bound"]) else "  !"
            lines.append(
                f"  {r['elevation']:>6.1f}{r['b']:>5.1f}{r['alpha_max_sum_abs']:>9.3f}"
                f"{r['alpha_max_abs']:>9.3f}{r['alpha_min']:>9.3f}{r['alpha_bound']:>8.3f}"
                f"{r['clear_scale_max']:>9.3f}{r['overcast_scale_max']:>8.3f}"
                f"{r['weight_max_sum_abs']:>9.3f}{r['weight_max_abs']:>9.3f}"
                f"{r['weight_min']:>9.3f}{r['weight_bound_ratio']:>7.3f}{ok}"
            )
    return "\n".join(lines)
