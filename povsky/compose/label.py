"""A clock label (local time, optionally date and place) drawn on 8-bit frames.

Each character is rendered once with Pillow (DejaVu Sans from matplotlib's data, so "ü" or
"—" in a place name is a glyph and not a box; :mod:`povsky.compose.fonts`) into a small
mask, texts are laid out from those masks, and drawing is one numpy blend of the label's
box: ``frame = frame * M + C`` with ``M = (1 - a_box)(1 - a_text)`` and ``C = 255 a_text``
precomputed (white text on a translucent dark box).
"""

from __future__ import annotations

import datetime as dt

import numpy as np
from PIL import Image, ImageDraw

from povsky.compose.fonts import text_font

__all__ = ["ClockLabel", "label_text"]


def label_text(
    time: dt.datetime, *, show_date: bool = False, place: str | None = None, seconds: bool = False
) -> str:
    """``07:45 EDT``, optionally ``  2026-06-21`` and ``  place``."""
    fmt = "%H:%M:%S" if seconds else "%H:%M"
    parts = [time.strftime(fmt)]
    zone = time.tzname()
    if zone:
        parts[0] += f" {zone}"
    if show_date:
        parts.append(time.strftime("%Y-%m-%d"))
    if place:
        parts.append(place)
    return "   ".join(parts)


def _font(size: int):
    """``(font, scalable)``: DejaVu Sans (non-ASCII characters too), else Pillow's default."""
    return text_font(size)


class ClockLabel:
    """Draws text labels on ``(H, W, 3)`` uint8 frames, cheaply.

    Glyph masks are rendered once per character (Pillow) and laid out by their advances
    (no kerning, which a clock label does not need); each distinct text's blend arrays are
    cached, so a day video renders each label once.
    ``position`` is one of ``bottom-left``, ``bottom-right``, ``top-left``, ``top-right``.
    The font height defaults to ``H / 16`` (15 px at 320x240, 30 px at 640x480) and shrinks
    when a text would be wider than the frame.
    """

    def __init__(self, height: int, width: int, position: str = "bottom-left",
                 size: int | None = None, opacity: float = 0.55) -> None:
        self.height, self.width = int(height), int(width)
        self.position = position
        self.size = int(size) if size else max(10, round(self.height / 16))
        self.opacity = float(opacity)
        self._cache: dict[str, tuple[int, int, np.ndarray, np.ndarray]] = {}
        self._glyphs: dict[tuple[int, str], tuple[np.ndarray, float, int]] = {}
        self._fonts: dict[int, tuple[object, bool]] = {}

    def _font(self, size: int):
        if size not in self._fonts:
            self._fonts[size] = _font(size)
        return self._fonts[size]

    def _glyph(self, size: int, ch: str) -> tuple[np.ndarray, float, int]:
        """(mask (h, w) float32 in [0, 1], advance, left overhang) of one character."""
        key = (size, ch)
        g = self._glyphs.get(key)
        if g is None:
            font, _ = self._font(size)
            ascent, descent = font.getmetrics()
            advance = float(font.getlength(ch))
            x0, _, x1, _ = font.getbbox(ch)
            left = max(0, -int(np.floor(x0)))
            w = max(1, int(np.ceil(max(x1, advance))) + left + 1)
            img = Image.new("L", (w, ascent + descent), 0)
            ImageDraw.Draw(img).text((left, 0), ch, fill=255, font=font)
            g = (np.asarray(img, dtype=np.float32) / 255.0, advance, left)
            self._glyphs[key] = g
        return g

    def _text_mask(self, text: str, size: int) -> np.ndarray:
        glyphs = [self._glyph(size, ch) for ch in text]
        h = glyphs[0][0].shape[0]
        pos, xs = 0.0, []
        for _mask, adv, left in glyphs:
            xs.append(int(round(pos)) - left)
            pos += adv
        shift = -min(0, *xs)
        width = max(x + shift + m.shape[1] for (m, _, _), x in zip(glyphs, xs, strict=True))
        out = np.zeros((h, width), dtype=np.float32)
        for (m, _, _), x in zip(glyphs, xs, strict=True):
            region = out[:, x + shift:x + shift + m.shape[1]]
            np.maximum(region, m, out=region)
        # trim the empty rows above and below the ink, but never inside the digits' rows, so
        # that the box does not jump from one clock text to the next
        ink = (out.max(axis=1) > 0) | self._digit_rows(size)
        rows = np.nonzero(ink)[0]
        return out[rows[0]:rows[-1] + 1]

    def _digit_rows(self, size: int) -> np.ndarray:
        rows = np.zeros(self._glyph(size, "0")[0].shape[0], dtype=bool)
        for ch in "0123456789:":
            rows |= self._glyph(size, ch)[0].max(axis=1) > 0
        return rows

    def _render(self, text: str) -> tuple[int, int, np.ndarray, np.ndarray]:
        size = self.size
        _, scalable = self._font(size)
        while True:
            m = self._text_mask(text, size)
            if not scalable and size > 11:  # bitmap font (no FreeType): scale the mask up
                k = max(1, round(size / 11))
                m = np.repeat(np.repeat(m, k, axis=0), k, axis=1)
            pad = max(2, size // 4)
            bh, bw = m.shape[0] + 2 * pad, m.shape[1] + 2 * pad
            if bw <= self.width or size <= 6 or not scalable:
                break
            size = max(6, int(size * self.width / bw) - 1)
        a_text = np.zeros((bh, bw), dtype=np.float32)
        a_text[pad:pad + m.shape[0], pad:pad + m.shape[1]] = m
        mult = (1.0 - self.opacity) * (1.0 - a_text)
        add = 255.0 * a_text + 0.5
        margin = max(2, self.size // 3)
        y = margin if self.position.startswith("top") else self.height - bh - margin
        x = self.width - bw - margin if self.position.endswith("right") else margin
        # a frame smaller than the margin (1x1, 2x2): the box starts inside it, clipped
        y, x = min(max(0, y), self.height), min(max(0, x), self.width)
        mult = mult[: self.height - y, : self.width - x]
        add = add[: self.height - y, : self.width - x]
        return y, x, mult[:, :, None], add[:, :, None]

    def draw(self, frame: np.ndarray, text: str) -> np.ndarray:
        """Blend ``text`` into ``frame`` (uint8 (H, W, 3)) in place; returns the frame."""
        if not text:
            return frame
        entry = self._cache.get(text)
        if entry is None:
            if len(self._cache) > 256:  # a day or a year: every text differs
                self._cache.clear()
            entry = self._cache[text] = self._render(text)
        y, x, mult, add = entry
        h, w = mult.shape[:2]
        region = frame[y:y + h, x:x + w]
        np.copyto(region, region * mult + add, casting="unsafe")
        return frame
