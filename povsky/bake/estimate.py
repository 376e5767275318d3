"""How long a bake's renders will take, from the seconds recorded for earlier renders.

Every finished image's record (``images/<key>.json``) keeps its render seconds, size and
quality; :func:`estimate_seconds` turns them into seconds per image at another size and
quality, :func:`estimate` into the plan's CPU and wall seconds for a number of renders.
"""

from __future__ import annotations

import json
import math
import os

import numpy as np

from povsky.atomic import read_limited
from povsky.bake.context import RECORD_MAX_BYTES, BakeContext
from povsky.errors import PovskyError
from povsky.pov.quality import Quality

__all__ = ["check_memory", "compose_memory", "estimate", "estimate_seconds", "memory_text"]

# Render-time model when nothing comparable was measured: overhead + rate * pixels * cost,
# calibrated on the bundled interior
# (measured: docs/results.md, "Measurements behind design choices").
_DEFAULT_OVERHEAD = 0.7
_DEFAULT_RATE = 2.1e-6  # seconds per rendered pixel at draft cost (count 40, recursion 1)
_RATE_MIN_PIXELS = 20000  # smaller renders are all overhead: no rate is measured from them
_MIN_PIXEL_SHARE = 0.1  # a render of _RATE_MIN_PIXELS or more spends at least this on pixels



def _cost_factor(quality: Quality) -> float:
    """Relative cost of a pixel: radiosity count x recursion (draft = 1)."""
    r = quality.radiosity
    return max(float(r.get("count", 40)), 1.0) * max(float(r.get("recursion_limit", 1)), 1.0) \
        / 40.0


def _read_records(ctx: BakeContext) -> list[dict]:
    out = []
    if not ctx.image_dir.is_dir():
        return out
    for path in ctx.image_dir.glob("*.json"):
        try:
            rec = json.loads(read_limited(path, "an image record", RECORD_MAX_BYTES))
            seconds = float(rec["seconds"])
        except (OSError, ValueError, KeyError, TypeError, PovskyError):
            continue
        if seconds > 0 and isinstance(rec.get("size"), list) and isinstance(
                rec.get("quality"), dict):
            out.append(rec)
    return out


def _light(rec: dict) -> dict:
    return rec["light"] if isinstance(rec.get("light"), dict) else {}


#: Without a measured direct-sun frame at the bake's size and quality, one is assumed to cost
#: this share of a basis image, as on the bundled interior at 320x240 medium
#: (measured: docs/results.md, "Measurements behind design choices").
_DIRECT_SHARE = 0.08


def sun_estimate(ctx: BakeContext, n_keys: int, n_direct: int) -> dict:
    """Seconds the sun pass's missing renders will take: ``n_keys`` bounced-light keys (a
    radiosity render and a radiosity-off one each) and ``n_direct`` direct-sun frames."""
    records = _read_records(ctx)
    per, _ = estimate_seconds(ctx, records)
    quality = ctx.options.quality.as_dict()
    size = list(ctx.options.size)
    direct = [float(r["seconds"]) for r in records if _light(r).get("kind") == "sun"
              and r["size"] == size and r["quality"] == quality]
    if direct:
        per_direct, source = float(np.median(direct)), f"measured: {len(direct)} frames"
    else:
        per_direct, source = _DIRECT_SHARE * per, f"assumed {_DIRECT_SHARE:g} of a basis image"
    jobs = max(1, ctx.options.jobs or os.cpu_count() or 1)
    cpu = n_keys * per * (1 + _DIRECT_SHARE) + n_direct * per_direct
    return {"keys": n_keys, "direct_frames": n_direct, "seconds_per_direct_frame":
            round(per_direct, 3), "direct_source": source, "cpu_seconds": round(cpu, 2),
            "wall_seconds": round(cpu / jobs, 2)}


def _pixels(size, quality: dict) -> float:
    return float(size[0]) * float(size[1]) * float(quality.get("supersample", 1)) ** 2


def _overhead(records: list[dict]) -> float:
    """Seconds a render costs whatever its size (process start, parse, pretrace).

    Only small renders (under 20000 pixels: pilots, probes) measure it, less the pixels'
    share the default rate gives them; without one, the default.  Never more than
    ``1 - _MIN_PIXEL_SHARE`` of the quickest render of at least 20000 pixels, whose pixels
    surely cost something: so a rate is always left to scale with pixels and quality.
    """
    small = [max(r["seconds"] - _DEFAULT_RATE * _pixels(r["size"], r["quality"])
                 * _record_cost(r), 0.0)
             for r in records if _pixels(r["size"], r["quality"]) < _RATE_MIN_PIXELS]
    overhead = min(small) if small else _DEFAULT_OVERHEAD
    big = [r["seconds"] for r in records if _pixels(r["size"], r["quality"]) >= _RATE_MIN_PIXELS]
    return min(overhead, (1.0 - _MIN_PIXEL_SHARE) * min(big)) if big else overhead


def _record_cost(rec: dict) -> float:
    q = rec["quality"]
    return _cost_factor(Quality(str(q.get("name")), dict(q.get("radiosity", {})),
                                int(q.get("supersample", 1))))


def estimate_seconds(ctx: BakeContext, records: list[dict] | None = None
                     ) -> tuple[float, str]:
    """Seconds per image at the context's size and quality, and where the figure comes from.

    Measured records (``images/*.json``) at this size and quality: their median.  Otherwise
    ``overhead + rate * pixels * cost`` (cost: radiosity count x recursion, draft = 1), so
    the figure grows with the requested pixels (supersampling included) and quality whatever
    was measured: the overhead from small renders (:func:`_overhead`), the rate per pixel from
    records of at least 20000 pixels (at this quality, else scaled by the cost), else this
    project's 2-core default.
    """
    quality = ctx.options.quality.as_dict()
    size = list(ctx.options.size)
    # radiosity-off renders (the sun's direct frames, the escape pass) cost a fraction of a
    # basis image: they would drag the median down
    records = [r for r in (_read_records(ctx) if records is None else records)
               if _light(r).get("radiosity", True) is not False]
    same = [r["seconds"] for r in records if r["size"] == size and r["quality"] == quality]
    if same:
        return float(np.median(same)), (f"measured: median of {len(same)} renders at "
                                        f"{size[0]}x{size[1]} {ctx.options.quality.name}")
    pixels = _pixels(size, quality)
    factor = _cost_factor(ctx.options.quality)
    overhead = _overhead(records)
    big = [r for r in records if _pixels(r["size"], r["quality"]) >= _RATE_MIN_PIXELS]
    # seconds per pixel at draft cost, from each big record
    rates = [(r["seconds"] - overhead) / _pixels(r["size"], r["quality"]) / _record_cost(r)
             for r in big if r["quality"] == quality]
    if rates:
        source = f"scaled by pixel count from {len(rates)} renders at {ctx.options.quality.name}"
    else:
        rates = [(r["seconds"] - overhead) / _pixels(r["size"], r["quality"]) / _record_cost(r)
                 for r in big]
        source = f"rough: scaled from {len(rates)} renders at other settings" if rates else ""
    if rates:
        rate = float(np.median(rates))
    else:
        rate = _DEFAULT_RATE
        source = ("rough: overhead of the pilot renders + a default rate" if records
                  else "rough default (nothing rendered yet in this bake directory)")
    return overhead + rate * factor * pixels, source


def estimate(ctx: BakeContext, n_render: int, n_total: int) -> dict:
    per, source = estimate_seconds(ctx)
    jobs = max(1, ctx.options.jobs or os.cpu_count() or 1)
    waves = math.ceil(n_render / jobs) if n_render else 0
    return {"images": n_total, "to_render": n_render, "reused": n_total - n_render,
            "seconds_per_image": round(per, 3), "source": source, "jobs": jobs,
            "cpu_seconds": round(per * n_render, 2), "wall_seconds": round(per * waves, 2)}


#: Composing may use at most this share of the machine's memory (the rest: the system, the
#: other programs, POV-Ray).
MEMORY_SHARE = 0.75
#: Direct-sun images kept in memory while composing (povsky.compose.outputs.SunLayer).
_DIRECT_SUN_BUDGET = 512 * 2**20


def machine_memory() -> int:
    """This machine's physical memory in bytes (0 when the system does not say)."""
    try:
        return int(os.sysconf("SC_PAGE_SIZE")) * int(os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 0


def _gb(n: float) -> str:
    if n >= 2**30:
        return f"{n / 2**30:.1f} GB"
    return f"{n / 2**20:.0f} MB" if n >= 2**20 else f"{max(1, round(n / 2**10))} KB"


def compose_memory(size: tuple[int, int], rows: int, direct_frames: int = 0) -> dict:
    """The memory a still or a video of a bake of ``rows`` basis images (sky, overcast,
    lamps, constant, two per bounced-light key) at ``size`` needs: the float32 basis read
    once and joined with the sun's rows (a second copy), the escape pass, the direct-sun
    images kept (up to their budget).  ``{"bytes", "image_bytes", "rows", "machine_bytes",
    "fits"}``."""
    width, height = size
    image = width * height * 3 * 4
    need = 2 * rows * image + 4 * image + min(direct_frames * image, _DIRECT_SUN_BUDGET)
    machine = machine_memory()
    return {"bytes": int(need), "image_bytes": int(image), "rows": int(rows),
            "machine_bytes": int(machine),
            "fits": bool(machine == 0 or need <= MEMORY_SHARE * machine)}


def memory_text(memory: dict) -> str:
    """``memory: composing needs about 1.2 GB of this machine's 23.5 GB``."""
    return (f"memory: composing needs about {_gb(memory['bytes'])} ({memory['rows']} basis "
            f"images of {_gb(memory['image_bytes'])}) of this machine's "
            f"{_gb(memory['machine_bytes'])}")


def check_memory(size: tuple[int, int], rows: int, direct_frames: int = 0, *,
                 likely_rows: int | None = None) -> dict:
    """:func:`compose_memory`, or PovskyError naming ``--size`` (and the largest size that
    would fit) when composing would not fit in this machine's memory.

    ``likely_rows``: ``rows`` is a lower bound (checked before a pilot chooses how many keys
    the bake gets) and this is the likelier count, which the suggested size is made for, so
    the user's next try is not refused again after the pilot."""
    memory = compose_memory(size, rows, direct_frames)
    if not memory["fits"]:
        width, height = size
        need = memory["bytes"] if likely_rows is None else max(
            memory["bytes"], compose_memory(size, likely_rows, direct_frames)["bytes"])
        shrink = math.sqrt(MEMORY_SHARE * memory["machine_bytes"] / need)
        raise PovskyError(
            f"--size {width}x{height}: composing this bake needs "
            f"{'at least ' if likely_rows is not None else ''}about "
            f"{_gb(memory['bytes'])} of memory ({rows} basis images of "
            f"{_gb(memory['image_bytes'])}, held twice while composing), more than this "
            f"machine's {_gb(memory['machine_bytes'])} allows ({MEMORY_SHARE:.0%}); choose a "
            f"smaller --size (about {max(1, int(width * shrink))}x"
            f"{max(1, int(height * shrink))} or less) or fewer images (--order)")
    return memory
