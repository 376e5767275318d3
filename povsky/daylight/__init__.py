"""Daylight as time and place give it: stage 2 of the pipeline, pure.

* :mod:`~povsky.daylight.frames` - compass (azimuth, elevation) <-> the math frame
  (x east, y north, z up) and a scene's own axes.
* :mod:`~povsky.daylight.sun` - the sun's position (pvlib's NREL SPA), sunrise and sunset.
* :mod:`~povsky.daylight.timeline` - a day's frames: times, suns and cloudiness b; weight
  tables as JSON/CSV.
* :mod:`~povsky.daylight.photometry` - the sun's beam in photometric units (gensky's sun):
  direct normal illuminance, the beam's colour next to a kcd/m^2 sky, the disc.
* :mod:`~povsky.daylight.sunpath` - key suns along the sun's path and linear interpolation
  between them.

Imports: numpy/pandas/pvlib and :mod:`povsky.errors` / :mod:`povsky.atomic` only; nothing of
the sky math, POV-Ray or compositing (``tests/test_layout.py`` checks it).
"""
