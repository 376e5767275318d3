"""``povsky view``: relight a bake live in the browser (a local web page composing on the GPU).

* :mod:`povsky.view.scene` -- what the page composes, from a bake directory: the layers
  (basis images, constant layer, the sun's bounced-light keys), the escape pass decoded for the
  exact seen sky, the direct-sun images, and per frame the weights, beam colour, clear-sky
  scale and automatic exposure, computed with the same code as ``povsky still``.
* :mod:`povsky.view.arrays` -- images as raw little-endian arrays with a small JSON header.
* :mod:`povsky.view.renders` -- the queue of direct-sun renders for times the bake lacks
  (one at a time, de-duplicated, the newest request first).
* :mod:`povsky.view.server` -- the HTTP server (stdlib ``ThreadingHTTPServer``, read-only,
  bound to 127.0.0.1 by default) serving the page (``static/``) and the endpoints.

Imports: the shared helpers, sky, daylight, :mod:`povsky.bake.bakedir` and compose; never
POV-Ray code: the job (:func:`povsky.api.view`) hands the server the callable that renders.
"""
