"""Baking: stage 4 of the pipeline, from a user's scene to a bake directory of basis images.

* :mod:`~povsky.bake.context` - bake options, the bake's context (rewritten scene, keys,
  directions), the bake-directory lock.
* :mod:`~povsky.bake.baker` - render the images a bake needs (keyed, incremental) and write
  the manifest; ``bake``, ``render_light``.
* :mod:`~povsky.bake.plan` - ``povsky plan``: what a request and a scene need
  (with :mod:`~povsky.bake.request`, :mod:`~povsky.bake.estimate` and
  :mod:`~povsky.bake.pilot`).
* :mod:`~povsky.bake.direct` - the light of a direct (ground-truth) render.
* :mod:`~povsky.bake.progress` - progress bars and lines for render jobs.
* :mod:`~povsky.bake.bakedir` - the read side: load and validate a bake directory.

Imports: :mod:`povsky.sky`, :mod:`povsky.daylight`, :mod:`povsky.pov` and the shared helpers;
never compositing or the report. Compositing reads bakes through :mod:`~povsky.bake.bakedir`
only, which imports no POV-Ray code (``tests/test_layout.py`` checks both).
"""
