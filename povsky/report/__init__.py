"""``povsky report``: stage 6, how accurate and how fast a bake is, measured.

* :mod:`~povsky.report.options` - report options and their parsing.
* :mod:`~povsky.report.run` - direct renders, bakes of every order and quality, the error split
  (linearity, sky fit, noise) against run time.
* :mod:`~povsky.report.sun` - the sun as an error source (the default; ``--no-sun``: the
  sky-only report): direct sun, bounced-light keys and their interpolation.
* :mod:`~povsky.report.markdown` - report.md.
* :mod:`~povsky.report.stability` - ``--stability``: the tables of
  :mod:`povsky.sky.stability` over orders and direction sets, stability.md.
* :mod:`~povsky.report.figures` - error-against-time and side-by-side figures.
* :mod:`~povsky.report.common` - helpers the parts share: logging, JSON-ready values, CSV,
  machine info, comparison metrics and their means.

Imports: every earlier stage and the shared helpers; only the CLI imports this package.
"""
