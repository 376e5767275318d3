"""What a scene fixes in front of its camera (screen.inc), for the no-sky refusal.

POV-Ray's ``screen.inc`` macros ``Screen_Plane`` and ``Screen_Object`` place an object in
front of the camera, moving with it.  A scene that shows only such a picture (POV-Ray's
``mesh_camera/baking_repair_seams.pov`` post-processes baked textures: a ``Screen_Plane``
over the whole view whose texture only glows) has no sky to relight; the sky-visibility
probe finds it black, and :func:`screen_hint` names the call behind it.
"""

from __future__ import annotations

from povsky.pov.analysis import Finding, SceneAnalysis

__all__ = ["screen_hint"]


def screen_hint(analysis: SceneAnalysis) -> tuple[Finding, str] | None:
    """The last ``Screen_Plane``/``Screen_Object`` call of the scene's own files and what to
    say about it, or None when there is none."""
    screens = analysis.of_kind("screen")
    if not screens:
        return None
    last = screens[-1]
    name = last.text.split("(", 1)[0]
    return last, (f"{name}(...) here (screen.inc) fixes a picture in front of the camera that "
                  "hides what is behind it, and its surfaces do not take light from the sky "
                  "(a post-processing scene, e.g. one that repairs baked textures, has no sky "
                  f"to change): bake the scene that renders the view itself, or leave out the "
                  f"{name}.")
