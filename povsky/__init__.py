"""povsky: daylight re-rendering for POV-Ray with steerable sky bases.

Implements Nimeroff, Simoncelli & Dorsey (1994), "Efficient Re-rendering of Naturally
Illuminated Environments". See ``docs/design.md`` for the module map.
"""

__version__ = "0.1.0"
