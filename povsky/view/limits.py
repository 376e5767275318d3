"""What the ``povsky view`` server accepts of a request before routing it.

* A refusal is :class:`RefusedError`: a status, a one-line message (the reply's JSON ``error``),
  extra headers (``Retry-After``) and whether the connection must close after the reply.
* :func:`body_length`: a request's body size from its headers.  A ``Content-Length`` that is
  not a plain decimal number (``abc``, ``-1``, ``+5``, ``5_0``, two different values) is a
  400; one over :data:`MAX_BODY` a 413; a ``Transfer-Encoding`` (chunked) a 411.  Each closes
  the connection: what follows the headers cannot be told apart from a next request, so it
  is never parsed as one.  The server reads a body within the limit whole (and ignores it).
* :func:`is_local`: whether a client address is this machine's (loopback, also as an
  IPv4-mapped IPv6 address).
"""

from __future__ import annotations

import ipaddress
import re
from email.message import Message

__all__ = ["MAX_BODY", "RefusedError", "body_length", "is_local"]

#: The largest request body read (bytes); the server's requests need none.
MAX_BODY = 64 * 1024

_DIGITS = re.compile(r"[0-9]+")


class RefusedError(Exception):
    """A request answered with ``status`` and ``{"error": message}``."""

    def __init__(self, status: int, message: str, *, headers: dict[str, str] | None = None,
                 close: bool = False) -> None:
        super().__init__(message)
        self.status = status
        self.headers = dict(headers or {})
        self.close = close


def body_length(headers: Message, limit: int = MAX_BODY) -> int:
    """The body's size in bytes (0 without ``Content-Length``), or :class:`RefusedError`."""
    if headers.get("Transfer-Encoding") is not None:
        raise RefusedError(411, "Transfer-Encoding is not accepted: send a Content-Length "
                      f"(at most {limit} bytes)", close=True)
    values = {v.strip() for v in headers.get_all("Content-Length") or []}
    if not values:
        return 0
    if len(values) > 1:
        raise RefusedError(400, "Content-Length given twice with different values", close=True)
    (raw,) = values
    if not _DIGITS.fullmatch(raw):
        shown = raw if len(raw) <= 40 else raw[:40] + "..."
        raise RefusedError(400, f"Content-Length {shown!r}: expected a number of bytes "
                      f"from 0 to {limit}", close=True)
    if len(raw) > 18 or int(raw) > limit:
        shown = raw if len(raw) <= 40 else raw[:40] + "..."
        raise RefusedError(413, f"Content-Length {shown}: the body is over this server's "
                      f"limit of {limit} bytes", close=True)
    return int(raw)


def is_local(address: str | None) -> bool:
    """Whether ``address`` (a client's IP address) is a loopback address of this machine."""
    if not address:
        return False
    try:
        ip = ipaddress.ip_address(address.split("%", 1)[0])
    except ValueError:
        return False
    mapped = getattr(ip, "ipv4_mapped", None)
    return bool((mapped or ip).is_loopback)
