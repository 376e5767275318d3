"""Compositing: stage 5 of the pipeline, from basis images and weights to stills and videos.

* :mod:`~povsky.compose.compositor` - weights x basis images, chunked, bounded memory.
* :mod:`~povsky.compose.tonemap` - exposure and tone curves, sRGB.
* :mod:`~povsky.compose.label` - the clock label burnt into frames.
* :mod:`~povsky.compose.video` - streamed, atomic MP4 writing.
* :mod:`~povsky.compose.constant` - the constant layer (fog and media glow), weight 1.
* :mod:`~povsky.compose.exactsky` - the exact sky where the camera sees it (from the escape
  pass), a per-frame correction.
* :mod:`~povsky.compose.outputs` - ``still`` and ``animate`` from a loaded bake, with the
  sun's layer.

Imports: :mod:`povsky.sky`, :mod:`povsky.daylight`, :mod:`povsky.bake.bakedir` (the manifest
reader) and the shared helpers. Nothing here knows POV-Ray, not even through another module
(``tests/test_layout.py`` checks it).
"""
