"""Baking: stage 4 of the pipeline, from a user's scene to a bake directory of basis images.

Preparing a bake:

* :mod:`~povsky.bake.context` - bake options, the bake's context (analysed and rewritten
  scene, frame, image keys), the bake-directory lock.
* :mod:`~povsky.bake.runners` - which engine runs the povray jobs: local processes or the
  ``--scheduler`` Dask cluster.
* :mod:`~povsky.bake.progress` - progress events of a group of renders (the caller draws them).

Rendering:

* :mod:`~povsky.bake.baker` - render the images a bake needs (keyed, incremental, batched as
  animation frames) and store them with their records (``ensure_images``), the manifest's
  content (``manifest_data``), one direct render (``render_light``).
* :mod:`~povsky.bake.execute` - the one bake pipeline: a plan's images, the escape pass,
  the constant layer, the sun pass, then the manifest; the complete basis (``bake``) is a
  plan like any other.
* :mod:`~povsky.bake.escape` - the escape pass: where camera rays reach the sky, for the
  exact sky in the composite.
* :mod:`~povsky.bake.constant` - the constant layer: the glow of fog and emitting media.
* :mod:`~povsky.bake.sun` - the sun pass: direct-sun frames, bounced-light keys, the
  manifest's ``sun`` section, extending a bake for new frames.
* :mod:`~povsky.bake.direct` - the light of a direct (ground-truth) render.

Planning (``povsky plan``, and ``bake``/``animate`` with a request):

* :mod:`~povsky.bake.request` - what a bake is for: each frame's sun and cloudiness.
* :mod:`~povsky.bake.plan` - the plan (what a request and a scene need, what is left out and
  why); :mod:`~povsky.bake.execute` renders it.
* :mod:`~povsky.bake.pilot` - the sky-visibility probe and the order pilot (small renders).
* :mod:`~povsky.bake.sunpilot` - the sun pilot: frames whose beam the camera does not see,
  bounced-light keys chosen by measured error, their fitted weights.
* :mod:`~povsky.bake.estimate` - render-time estimates from the seconds of earlier renders.
* :mod:`~povsky.bake.plantext` - the plan as text.

Reading:

* :mod:`~povsky.bake.manifest` - the one reader and writer of ``manifest.json`` (format
  version and section types checked, written atomically).
* :mod:`~povsky.bake.bakedir` - the read side: load and validate a bake directory, image and
  sun weights per frame.

Imports: :mod:`povsky.sky`, :mod:`povsky.daylight`, :mod:`povsky.pov` and the shared helpers;
never compositing or the report. Compositing reads bakes through :mod:`~povsky.bake.bakedir`
only, which imports no POV-Ray code (``tests/test_layout.py`` checks both).
"""
