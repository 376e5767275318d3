"""Quality presets: radiosity and sampling settings that keep rendering linear in the light.

Every setting here is decided by geometry, never by brightness (``docs/pov-facts.md``): no
``max_sample`` (it clamps brightness), no adaptive anti-aliasing and no jitter (adaptive AA
compares colours).
Anti-aliasing is done instead by rendering ``supersample`` times larger and box-filtering,
which is exactly linear. The same settings are used for every basis image and direct render.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from povsky.errors import ParameterError

_BASE_RADIOSITY: dict[str, float] = {
    "pretrace_start": 0.08,
    "pretrace_end": 0.04,
    "count": 40,
    "nearest_count": 5,
    "error_bound": 1.5,
    "recursion_limit": 1,
    "low_error_factor": 0.5,
    "gray_threshold": 0.0,
    "minimum_reuse": 0.015,
    "brightness": 1.0,
    "adc_bailout": 0.005,
}

#: Radiosity keys a user may override; ``max_sample`` is refused on purpose.
ALLOWED_KEYS = frozenset(_BASE_RADIOSITY)
_INTEGER_KEYS = frozenset({"count", "nearest_count", "recursion_limit"})


@dataclass(frozen=True)
class Quality:
    """A named set of render settings."""

    name: str
    radiosity: dict[str, float] = field(default_factory=dict)
    supersample: int = 1

    def sdl(self, indent: str = "    ") -> str:
        """The body of a ``radiosity { }`` block."""
        lines = [f"{indent}always_sample off"]
        for key in sorted(self.radiosity):
            value = self.radiosity[key]
            text = str(int(value)) if key in _INTEGER_KEYS else repr(float(value))
            lines.append(f"{indent}{key} {text}")
        return "\n".join(lines)

    def as_dict(self) -> dict:
        return {"name": self.name, "radiosity": dict(self.radiosity),
                "supersample": self.supersample}


PRESETS: dict[str, Quality] = {
    "draft": Quality("draft", dict(_BASE_RADIOSITY), supersample=1),
    "medium": Quality("medium", {**_BASE_RADIOSITY, "pretrace_end": 0.02, "count": 120,
                                 "nearest_count": 7, "error_bound": 0.8,
                                 "recursion_limit": 2}, supersample=2),
    "final": Quality("final", {**_BASE_RADIOSITY, "pretrace_end": 0.01, "count": 300,
                               "nearest_count": 10, "error_bound": 0.4,
                               "recursion_limit": 3}, supersample=3),
}


def get_quality(name: str, overrides: str | None = None, supersample: int | None = None) -> Quality:
    """A preset by name, with optional ``key=value,...`` radiosity overrides (``--radiosity``)."""
    if name not in PRESETS:
        raise ParameterError("quality", f"unknown preset {name!r}; choose one of "
                             f"{', '.join(PRESETS)}")
    quality = PRESETS[name]
    radiosity = dict(quality.radiosity)
    custom = False
    for item in filter(None, (overrides or "").split(",")):
        key, sep, value = item.partition("=")
        key = key.strip()
        if key == "max_sample":
            raise ParameterError("radiosity", "max_sample clamps brightness and breaks linearity; "
                              "povsky never sets it")
        if not sep or key not in ALLOWED_KEYS:
            raise ParameterError("radiosity", f"expected key=value with key one of "
                              f"{', '.join(sorted(ALLOWED_KEYS))}; got {item!r}")
        try:
            radiosity[key] = float(value)
        except ValueError:
            raise ParameterError("radiosity", f"{key} needs a number, got {value!r}") from None
        custom = True
    if supersample is not None:
        if supersample < 1 or supersample > 8:
            raise ParameterError("supersample", "expected a whole number from 1 to 8")
        custom = custom or supersample != quality.supersample
    label = f"{name}+custom" if custom else name
    return replace(quality, name=label, radiosity=radiosity,
                   supersample=supersample or quality.supersample)
