"""The one exception type users see: a clear message, shown by the CLI with a non-zero exit."""

import re


class PovskyError(Exception):
    """A user-facing error. The message names the file, line or option and what to do."""


class RankDeficientError(PovskyError, ValueError):
    """A set of basis directions does not span the steerable space."""


class ParameterError(PovskyError):
    """A bad value of one parameter of a library call (:mod:`povsky.api`).

    ``parameter`` is the Python name (``sun_tolerance``); the command line shows its flag
    (``--sun-tolerance``) instead.  ``detail`` may name the other parameters listed in
    ``refs`` as ``{name}``.  ``str()`` is ``"parameter: detail"`` with the names as they are.
    """

    def __init__(self, parameter: str, detail: str, *, refs: tuple[str, ...] = ()):
        self.parameter = parameter
        self.detail = detail
        self.refs = tuple(refs)
        super().__init__(self.text(str))

    def text(self, name_of) -> str:
        """The message with its parameters named by ``name_of`` (e.g. their flags)."""
        detail = re.sub(r"\{([a-z_]+)\}", lambda m: name_of(m.group(1))
                        if m.group(1) in self.refs else m.group(0), self.detail)
        return f"{name_of(self.parameter)}: {detail}"


def check(parameter: str, ok: bool, expected: str, got: object = None) -> None:
    """ParameterError ``parameter: expected ...; got ...`` unless ``ok``."""
    if not ok:
        raise ParameterError(parameter, f"expected {expected}"
                             + (f"; got {got!r}" if got not in (None, "") else ""))
