"""Everything POV-Ray-specific in povsky: stage 3 of the pipeline.

Imports: :mod:`povsky.sky` (sky functions become SDL), :mod:`povsky.daylight` (scene frames)
and :mod:`povsky.errors` / :mod:`povsky.atomic`; never baking, compositing or the report
(``tests/test_layout.py`` checks it).

Scene reading and rewriting:

* :mod:`povsky.pov.tokenizer` — the SDL tokenizer (nested block comments, strings, directives,
  byte offsets) and small token-level helpers (brace matching, literal values).
* :mod:`povsky.pov.includes` — where POV-Ray finds an ``#include``.
* :mod:`povsky.pov.analysis` — what an analysis finds (findings, includes, blocks, file:line).
* :mod:`povsky.pov.scene` — ``analyze(scene)``: what a scene and its local includes contain
  (sky, radiosity, lights, camera up axis, emission, version, gamma...), with file:line.
* :mod:`povsky.pov.rewrite` — ``rewrite(analysis, out_dir, lights, layer=...)``: one copy per
  layer (sky, lamps, constant, full) with the scene's sky and radiosity removed, literal edits
  only; the driver contract. :mod:`povsky.pov.fogsplit` splits a fog into glow and attenuation.
* :mod:`povsky.pov.domes` (:mod:`povsky.pov.domeshape`) — sky domes to cut, ``--keep-dome``,
  and the check that the sky still reaches the camera.
* :mod:`povsky.pov.inspect_report` — the ``povsky inspect`` text and JSON.
* :mod:`povsky.pov.scenesun` — the scene's own sun (``parallel`` or far light_source), its
  design and ``--scene-sun``; :mod:`povsky.pov.lightbody` reads light and camera blocks,
  :mod:`povsky.pov.sunprobe` has POV-Ray evaluate computed positions (parse only).

Rendering:

* :mod:`povsky.pov.lights` — light definitions (sky terms, basis, overcast, lamps, direct).
* :mod:`povsky.pov.skysdl`, :mod:`povsky.pov.templates` — the sky_sphere SDL and ini files.
* :mod:`povsky.pov.quality` — quality presets (radiosity settings, supersampling).
* :mod:`povsky.pov.runner` — the ``JobRunner`` interface and the local single-thread pool;
  :mod:`povsky.pov.farm` the Dask cluster runner; :mod:`povsky.pov.safepaths` names povray can
  take; :mod:`povsky.pov.parsecheck` a failed parse at the user's file:line.

POV-Ray 3.7.0.10 behaviour these rely on, measured with tiny renders (the tests re-check it):

* Block comments nest; ``//`` and ``"`` mean nothing inside one. Strings may span lines.
* ``#include "name"`` is looked up relative to the current directory — also from a nested
  include, never relative to the including file — then the ini ``Library_Path`` entries, then
  ``+L``. ``name.inc`` is tried in every directory before ``name`` itself.
* With radiosity on and no sky, finish ``ambient`` (default 0.1) is ignored when the scene's
  final ``#version`` is >= 3.7, but lights surfaces in legacy scenes (< 3.7, and scenes without
  ``#version``, which run as 3.62); ``emission 0`` does not stop it, ``ambient_light 0`` does.
  Lamps layer + sky layer then add up to the render of both (to half-float precision).
* A later ``emission`` in a finish (or media), or ``color`` in a fog, overrides an earlier one;
  ``emission`` parses under every ``#version`` (3.1-3.7), but a directive (``#if``) inside the
  finish of the last texture of a layered ``#declare``d texture does not parse.
* ``assumed_gamma``: POV-Ray keeps the first and ignores later ones; anything but 1 (or the
  legacy "gamma off") makes the image non-linear in the sky.
* The last ``sky_sphere``/``background``/``ambient_light`` wins; a ``#declare``d sky_sphere does
  nothing until used.
"""
