"""Where povsky's own data files are: the SDL/ini templates and the bundled scenes.

They live at the top of the repository (``templates/``, ``scenes/``), where the design puts
them; a wheel carries them inside the package (``povsky/templates``, ``povsky/scenes``, mapped
by ``pyproject.toml``'s ``force-include``), so an installed povsky finds them there and a
source checkout (or an editable install) finds them at the top level.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent

#: The scene ``povsky animate`` / ``plan`` / ``report`` use when none is given.
DEFAULT_SCENE_NAME = "interior.pov"


@cache
def data_dir(name: str) -> Path:
    """The folder ``name`` (``"templates"`` or ``"scenes"``): inside the installed package,
    else at the top of the source tree.  FileNotFoundError names both places if neither has it."""
    candidates = (_PACKAGE / name, _PACKAGE.parent / name)
    for folder in candidates:
        if folder.is_dir():
            return folder
    raise FileNotFoundError(f"povsky's {name!r} folder is missing (looked in "
                            + ", ".join(map(str, candidates)) + "); reinstall povsky")


def bundled_scene(name: str = DEFAULT_SCENE_NAME) -> Path:
    """A scene shipped with povsky (``interior.pov``, ``outdoor.pov``)."""
    return data_dir("scenes") / name


def is_packaged(path: str | Path) -> bool:
    """True for a file inside the installed package (a bundled scene of a wheel install):
    nothing povsky makes may be written beside it."""
    try:
        Path(path).resolve().relative_to(_PACKAGE)
    except ValueError:
        return False
    return True


def beside(scene: str | Path, suffix: str) -> Path:
    """``SCENE<suffix>`` beside the scene (``room.povsky`` for ``room.pov``); for a scene
    shipped inside the installed package, in the current folder instead."""
    scene = Path(scene)
    name = scene.stem + suffix
    return Path.cwd() / name if is_packaged(scene) else scene.with_name(name)


def template_path(name: str) -> Path:
    """The template file ``name`` (FileNotFoundError naming the folder when it is missing)."""
    path = data_dir("templates") / name
    if not path.is_file():
        raise FileNotFoundError(f"povsky template {name!r} not found in {path.parent}")
    return path
