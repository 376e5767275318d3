"""Which scene a bake directory's images come from, and whether it is still that scene.

A bake's ``manifest.json`` names its scene (``scene.path``, its ``sha256`` and its includes'):

* :func:`scene_change` compares those hashes with the files as they are now.  A ``still`` or
  ``animate`` of a bake whose scene was edited since composes the images of the scene as it
  was: the command says so (a warning naming the scene and what changed) before composing.
  A scene that is not there at all (a bake received from someone else) is no change.
* :func:`scene_run_note` is what a composing command says before it renders anything with
  the manifest's scene (a sun the bake has not rendered yet): a bake received from someone
  else runs the scene *its manifest names*, which may be one shipped inside it.  That scene
  is confined like any other (:mod:`povsky.pov.filewrites` refuses its writes outside the
  bake directory before any render, :mod:`povsky.pov.confine` has the kernel refuse the
  rest), and the note names it.
"""

from __future__ import annotations

from pathlib import Path

from povsky.bake.context import sha256_file

__all__ = ["rerun_scene", "scene_change", "scene_changes", "scene_run_note"]


def _changed(path: Path, digest: object) -> str | None:
    """How ``path`` differs from the recorded ``digest``, or None when it does not."""
    if not path.is_file():
        return f"{path} is missing"
    try:
        now = sha256_file(path)
    except OSError as exc:
        return f"{path} cannot be read ({exc.strerror or exc})"
    return None if now == digest else f"{path} was edited"


def scene_changes(manifest: dict) -> list[str]:
    """How the bake's scene files differ from the manifest's hashes (``X was edited``, ``X is
    missing``); empty when they match, or when the main scene is not there at all."""
    scene = manifest.get("scene") if isinstance(manifest, dict) else None
    if not isinstance(scene, dict) or not isinstance(scene.get("path"), str):
        return []
    main = Path(scene["path"])
    if not main.is_file():
        return []  # not here (a received bake): nothing to compare
    changes = [c for c in [_changed(main, scene.get("sha256"))] if c]
    includes = scene.get("includes")
    if isinstance(includes, dict):
        changes += [c for p, d in sorted(includes.items()) if (c := _changed(Path(p), d))]
    return changes


def scene_change(manifest: dict, bake_dir: Path, output: str = "image") -> str | None:
    """The warning for a bake whose scene changed since it was baked, else None."""
    changes = scene_changes(manifest)
    if not changes:
        return None
    main = manifest["scene"]["path"]
    more = f" (and {len(changes) - 1} more)" if len(changes) > 1 else ""
    return (f"{main} changed since {bake_dir} was baked ({changes[0]}{more}): this {output} "
            "shows the scene as it was baked, not as it is now; bake it again (povsky bake "
            f"{main} --out {bake_dir}) to see the change")


def scene_run_note(scene: Path, manifest_path: Path, bake_dir: Path) -> str:
    """What is said before rendering with the scene a bake's manifest names."""
    inside = " (a scene shipped inside the bake directory)" if Path(scene).resolve(
    ).is_relative_to(Path(bake_dir).resolve()) else ""
    return (f"rendering with the scene {scene}{inside}, as named in {manifest_path}; its "
            f"povray may write files only inside {bake_dir}")


def rerun_scene(record: dict, bake_dir: Path, matches: str) -> Path:
    """The scene a bake's manifest ``record`` names, checked before rendering more images
    into ``bake_dir`` with it: refused in one line when it is missing or changed since (the
    new images would not match ``matches``, e.g. "the bake's images"), else its run note
    (:func:`scene_run_note`) said through the progress callback."""
    from povsky import progress
    from povsky.bake import manifest
    from povsky.errors import PovskyError

    scene = Path(record["scene"]["path"])
    changes = scene_changes(record)  # the main file and its includes
    if not scene.is_file() or changes:
        what = f"changed ({changes[0]})" if changes else "is missing"
        raise PovskyError(f"{scene}: the scene {what} since {bake_dir} was baked, so a sun "
                          f"render now would not match {matches}; bake it again "
                          "(povsky bake / animate SCENE.pov)")
    # a received bake runs the scene its manifest names: say which
    progress.message(scene_run_note(scene, Path(bake_dir) / manifest.MANIFEST, bake_dir))
    return scene
