"""Sensors: where povsky measures daylight (points, work planes, their hemisphere rays) and
the daylighting metrics of an hour-by-sensor illuminance matrix (daylight factor, DA, sDA,
ASE, UDI, cDA).  Pure numpy: imports only povsky's base helpers, ``povsky.sky`` and
``povsky.daylight``; POV-Ray's side of the sensors lives in ``povsky.pov.sensorcam``."""
