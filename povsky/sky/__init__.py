"""The sky's pure mathematics: stage 1 of the pipeline.

Sky models of the separable form ``phi(u) f(u . s)`` (CIE general skies, the paper's clear and
overcast skies, eqs. (8)-(9)), polynomial fits of the indicatrix (eq. (11)), real spherical
harmonics, steering weights (eqs. (5)-(7), (12)-(13)), direction sets, key suns of a request,
per-frame image weights, and the diagnostics and numerical stability of a basis.

Imports: numpy/scipy and :mod:`povsky.errors` / :mod:`povsky.atomic` only. Nothing here knows
POV-Ray, a bake directory, a date or an image file (``tests/test_layout.py`` checks it).

* :mod:`~povsky.sky.models` - CIE skies, L1/L2/L3 (section 4.3), zenith luminances.
* :mod:`~povsky.sky.fit` - Legendre least-squares fits of L3 of any order.
* :mod:`~povsky.sky.sh` - real spherical harmonics.
* :mod:`~povsky.sky.steering` - steering weights by SH + SVD pseudo-inverse; overcast v0.
* :mod:`~povsky.sky.directions` - the paper's and the optimised direction sets.
* :mod:`~povsky.sky.scales` - each frame's clear and overcast scales (eq. (12), section 4.4).
* :mod:`~povsky.sky.keysuns` - request-aware bases: key suns, least-squares weights.
* :mod:`~povsky.sky.weights` - a bake's per-frame image weights.
* :mod:`~povsky.sky.illuminance` - horizontal illuminance of a frame's composed sky.
* :mod:`~povsky.sky.colour` - the colour of daylight: the sky's chromaticity (Preetham,
  Shirley & Smits 1999), the sun's colour from its spectral transmittance, xyY -> linear sRGB.
* :mod:`~povsky.sky.colourfit` - per-channel image weights of the coloured sky (least
  squares in the bake's basis).
* :mod:`~povsky.sky.diagnostics`, :mod:`~povsky.sky.stability` - conditioning, noise gain,
  sweeps, negativity of composites, a scene's sky visibility.

Data: ``povsky/sky/data/directions.json``, the optimised direction sets;
``cie1931_2deg_5nm.csv`` (CIE 015:2004) and ``spectrl2_380_780.csv`` (Bird & Riordan 1986),
the colour tables.
"""
