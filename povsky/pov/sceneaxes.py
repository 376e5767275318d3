"""The scene's axes from its camera and its ground: the up axis (and why) and whether the
camera is mirrored (its handedness).

:class:`AxesMixin` is the part of the scene analyzer (:mod:`povsky.pov.scene`) that turns
what the scan recorded -- ``cameras``, ``declared_cameras``, ``grounds`` (top-level planes
along an axis) -- into results; it warns through the analyzer's ``warn`` and adds its notes
to ``up_notes``.  The helpers read camera vectors from tokens.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from povsky.pov.analysis import Vec3
from povsky.pov.tokenizer import Token, TokenKind, Value, eval_literal

__all__ = ["AxesMixin", "camera_vector", "unit3"]


class AxesMixin:
    """Up axis and handedness of the analysed scene (mixed into the scene analyzer)."""

    def camera_handedness(self) -> tuple[int, str]:
        """+1 for POV-Ray's usual left-handed camera ((up x direction) . right > 0), -1 for a
        mirrored (right-handed, CAD-style) camera, with where that was read."""
        if not self.cameras:
            return 1, "default left-handed (no camera statement)"
        cam = self.cameras[-1]
        axes: dict[str, Vec3 | None] = {}
        chain, seen = cam, set()
        while chain is not None and id(chain) not in seen:
            seen.add(id(chain))
            for key, value in chain.axes.items():
                axes.setdefault(key, value)
            chain = self.declared_cameras.get(chain.ref or "")
        where = f"{self.rel(cam.file)}:{cam.line}"
        sign = _handedness_of(axes)
        if sign is None:
            self.warn(f"camera at {where}: its up/right/direction vectors are not literal, so "
                      "povsky cannot tell whether the image is mirrored; it assumes POV-Ray's "
                      "usual left-handed camera (east = up x north)")
            return 1, f"assumed left-handed (camera at {where} not literal)"
        if sign < 0:
            return -1, (f"right-handed camera at {where} ((up x direction) . right < 0): the "
                        "image is mirrored, so east = north x up")
        return 1, f"left-handed camera at {where}"

    def up_axis(self) -> tuple[Vec3, str]:
        """The scene's up axis and why: the ground (a top-level ``plane`` along an axis) over
        the camera's ``sky`` when they disagree (a top view's sky points along the picture,
        not up), else the camera's sky (POV-Ray's default <0,1,0>).  ``--up`` (bake, plan,
        inspect ...) overrides both.  A note in ``up_notes`` says when the sky was overruled
        or when nothing decides and the camera looks straight along its sky."""
        vec, text = self._camera_up()
        axes = {g for g, _ in self.grounds}
        if len(axes) == 1:
            ground, where = next(iter(axes)), self.grounds[0][1]
            if sum(a * b for a, b in zip(ground, vec, strict=True)) > 0.999999:
                return vec, text
            name = _axis_name(ground)
            note = (f"up axis {name}, the normal of the ground plane at {where}: {text} "
                    f"({_axis_name(vec)}) is overruled (a top view's sky points along the "
                    "picture, not up); give --up if that is wrong")
            self.up_notes.append(note)
            return ground, (f"{name} from the ground plane at {where} ({text}, "
                            f"{_axis_name(vec)}, overruled)")
        if len(axes) > 1:
            return vec, text + " (ground planes along several axes do not decide)"
        look = self._look_direction()
        if look is not None and abs(sum(a * b for a, b in zip(look, vec, strict=True))) > 0.999:
            self.up_notes.append(
                f"the up axis is ambiguous: the camera looks straight along its sky "
                f"({_axis_name(vec)}, {text}) and no ground plane decides; povsky takes "
                f"{_axis_name(vec)}: give --up (e.g. --up +y) to say which axis is up")
            return vec, text + " (ambiguous: the camera looks along it; give --up)"
        return vec, text

    def _look_direction(self) -> Vec3 | None:
        """The last camera's unit view direction from literal location and look_at."""
        if not self.cameras:
            return None
        cam = self.cameras[-1]
        loc, at = (_vector3(v) for v in (cam.location, cam.look_at))
        if loc is None or at is None:
            return None
        return unit3(tuple(b - a for a, b in zip(loc, at, strict=True)))

    def _camera_up(self) -> tuple[Vec3, str]:
        statements = self.cameras
        if not statements:
            return (0.0, 1.0, 0.0), "default +y (the scene has no camera statement)"
        cam = statements[-1]
        chain = [cam]
        while not chain[-1].has_sky and chain[-1].ref in self.declared_cameras:
            nxt = self.declared_cameras[chain[-1].ref or ""]
            if any(nxt is c for c in chain):
                break
            chain.append(nxt)
        src = chain[-1]
        where = f"{self.rel(cam.file)}:{cam.line}"
        if len(statements) > 1:
            self.warn(
                f"the scene has {len(statements)} camera statements; POV-Ray uses the last one "
                f"({where}), and so does povsky for the up axis"
            )
        vec = unit3(src.sky) if src.has_sky else (0.0, 1.0, 0.0)
        cams = [cam] if src is cam else [cam, src]
        tilts = [t for c in cams for t in c.transforms]
        for c in cams:
            for rot, line in c.rotations:
                about_up = vec is not None and all(
                    r == 0 or abs(u) > 0.999999 for r, u in zip(rot, vec, strict=True))
                if not about_up:
                    tilts.append(f"'rotate' at line {line}")
        for t in tilts:
            self.warn(f"camera at {where}: {t} may tilt the camera's sky; povsky ignores "
                      "camera transforms for the up axis")
        if not src.has_sky:
            return (0.0, 1.0, 0.0), f"default +y (the camera at {where} has no sky vector)"
        sky_where = f"{self.rel(src.sky_file or src.file)}:{src.sky_line}"
        if vec is None:
            self.warn(
                f"camera sky at {sky_where} ('{src.sky_text}') is not a literal vector; "
                "povsky assumes +y up: set the up axis explicitly if that is wrong"
            )
            return (0.0, 1.0, 0.0), f"default +y (camera sky at {sky_where} is not a literal)"
        text = f"camera sky at {sky_where}"
        if src is not cam:
            text += f" (declared camera {src.declared}, used at {where})"
        return vec, text



_DEFAULT_CAMERA_AXES: dict[str, Vec3] = {
    "up": (0.0, 1.0, 0.0), "right": (1.33, 0.0, 0.0), "direction": (0.0, 0.0, 1.0)}
_AXIS_NAMES: dict[str, Vec3] = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _vector3(value: Value | None) -> Vec3 | None:
    """A literal vector, or a number promoted to one as POV-Ray does (``look_at 0``)."""
    if isinstance(value, int | float):
        return (float(value),) * 3  # type: ignore[return-value]
    if isinstance(value, tuple) and len(value) == 3:
        return value  # type: ignore[return-value]
    return None


def _axis_name(v: Vec3) -> str:
    for name, axis in _AXIS_NAMES.items():
        for sign in (1.0, -1.0):
            if all(abs(sign * a - b) < 1e-6 for a, b in zip(axis, v, strict=True)):
                return ("+" if sign > 0 else "-") + name
    return "<" + ", ".join(f"{c:g}" for c in v) + ">"


def _handedness_of(axes: dict[str, Vec3 | None]) -> float | None:
    up, right, direction = (axes.get(k, _DEFAULT_CAMERA_AXES[k])
                            for k in ("up", "right", "direction"))
    if up is None or right is None or direction is None:
        return None
    cross = (up[1] * direction[2] - up[2] * direction[1],
             up[2] * direction[0] - up[0] * direction[2],
             up[0] * direction[1] - up[1] * direction[0])
    triple = sum(c * r for c, r in zip(cross, right, strict=True))
    return None if abs(triple) < 1e-12 else math.copysign(1.0, triple)


def camera_vector(tokens: Sequence[Token], i: int) -> Vec3 | None:
    """A camera vector after ``up``/``right``/``direction``: a literal, or ``[-]axis * ...``.

    ``right -x*image_width/image_height`` is common; its scale is taken as positive.
    """
    value, _ = eval_literal(tokens, i)
    if isinstance(value, tuple) and len(value) == 3:
        return value
    if isinstance(value, int | float):
        return None
    sign, j = 1.0, i
    if j < len(tokens) and tokens[j].is_punct("-"):
        sign, j = -1.0, j + 1
    if j < len(tokens) and tokens[j].kind is TokenKind.IDENT and tokens[j].text in _AXIS_NAMES:
        follows = tokens[j + 1] if j + 1 < len(tokens) else None
        if follows is None or follows.is_punct("*") or follows.kind is not TokenKind.PUNCT:
            return tuple(sign * v for v in _AXIS_NAMES[tokens[j].text])  # type: ignore[return-value]
    return None


def unit3(value: Value | None) -> Vec3 | None:
    if not isinstance(value, tuple) or len(value) != 3:
        return None
    norm = math.sqrt(sum(v * v for v in value))
    if norm == 0 or not math.isfinite(norm):
        return None
    return (value[0] / norm, value[1] / norm, value[2] / norm)
