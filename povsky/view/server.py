"""The ``povsky view`` web server: the page's files and the bake's images, read-only.

Routes (GET unless said; nothing else is served):

* ``/`` and ``/static/NAME``: the page (``povsky/view/static/``; only the files shipped
  there, listed when the server starts, never a path built from the URL).
* ``/api/info``: the bake's description (:meth:`ViewScene.info`) and the view's defaults.
* ``/api/ping``: ``{"ok": true}`` and nothing else (the page's check, every 2 s, that the
  server still runs).
* ``/api/day?date=&b=&lamps=&sun=&sky=&colour=&cie=``: the day's table (:meth:`ViewScene.day`;
  ``colour``: ``preetham`` or ``none``, default the view's ``sky_colour``; ``cie``: ``1``-``15``,
  each frame's sky that CIE general sky as ``povsky still --sky-model cie:N``, empty for the
  bake's own, default the view's ``sky_model``; ``sky`` is the exact-sky flag).
* ``/api/frame?date=&time=HH:MM&b=&lamps=&sun=&sky=&colour=&cie=``: one frame, as ``povsky
  still``; a frame of another sky than the bake's names its exact seen sky image
  (``sky_image``: ``/api/sky-image?`` the same query, :meth:`ViewScene.sky_image`, raw
  float32; the page's shader computes the bake's own sky only).
* ``POST /api/render?date=&time=``: queue the direct-sun render of that time
  (:class:`~povsky.view.renders.SunRenders`); ``GET`` the same URL: its state.  A render
  writes into the bake directory, so one asked for by another machine (the server bound
  with ``--host``) is refused (403) unless ``allow_remote_renders`` (``--allow-remote-renders``).
* ``POST /api/extend?date=&b=``: a day the bake does not serve (its table says
  ``"served": false``): queue the rendering of what it lacks into the bake
  (:class:`~povsky.view.renders.Extensions`, one at a time, in the background; the server
  reloads the bake when it is done, and the day's table is computed again); ``GET``: its
  state.  Refused to other machines as a direct-sun render is.
* ``/data/layer/I``, ``/data/escape/direction``, ``/data/escape/tl2``, ``/data/direct/ID``:
  images in :mod:`povsky.view.arrays`' raw format.  A direct-sun image is found by its id in
  the manifest; a file that resolves outside the bake directory (a symlink) is refused.

Bound to 127.0.0.1 by default; requests whose ``Host`` header names another machine are
refused while bound to a loopback address (DNS rebinding).  Errors are JSON
``{"error": "..."}`` with a 4xx/5xx status; the page shows them.  A request's body is read
whole up to :data:`~povsky.view.limits.MAX_BODY` (a bad or too large ``Content-Length``: a
400 or 413 and the connection closed, :mod:`povsky.view.limits`); day tables are computed
one at a time, a full queue answered 503 (:mod:`povsky.view.daytables`).  A failing request
is one line in the log (``logging``, "povsky.view"), never a traceback on the terminal.
"""

from __future__ import annotations

import contextlib
import errno
import json
import logging
import mimetypes
import re
import socket
import sys
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, unquote, urlsplit

from povsky.errors import ParameterError, PovskyError
from povsky.sky.colour import SKY_COLOURS
from povsky.view import arrays
from povsky.view.daytables import DayTables
from povsky.view.limits import RefusedError, body_length, is_local
from povsky.view.renders import Extensions, SunRenders
from povsky.view.scene import ViewScene

__all__ = ["STATIC", "ViewServer", "exposure_warning", "listen_address"]

_LOG = logging.getLogger("povsky.view")

STATIC = Path(__file__).resolve().parent / "static"
_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]*$")
_TYPES = {".js": "text/javascript", ".html": "text/html", ".css": "text/css",
          ".svg": "image/svg+xml"}


def listen_address(host: str, port: int) -> tuple[int, tuple]:
    """(address family, socket address) to listen on ``host``:``port``; a name that does not
    resolve is a :class:`~povsky.errors.ParameterError` of ``host``."""
    try:
        found = socket.getaddrinfo(host, port, type=socket.SOCK_STREAM,
                                   flags=socket.AI_PASSIVE)
    except (socket.gaierror, UnicodeError) as exc:
        raise ParameterError("host", f"{host!r} is not an address or a name that resolves "
                             f"({getattr(exc, 'strerror', None) or exc}); give an address "
                             "of this machine (127.0.0.1: only this machine, 0.0.0.0: every "
                             "network)") from None
    family, _, _, _, address = found[0]
    return family, address


def exposure_warning(host: str, port: int, renders: bool, allow_remote_renders: bool) -> str:
    """What the startup warning says others can do when the server listens beyond loopback."""
    head = (f"serving on {host}, not only this machine: anyone who can reach port {port} "
            "sees the bake's images")
    if not renders:
        return head + " (read-only: --no-render)"
    if allow_remote_renders:
        return head + (" and can start direct-sun renders that write into the bake directory "
                       "(--allow-remote-renders)")
    return head + ("; renders asked for by other machines are refused (--allow-remote-renders "
                   "lets them render into the bake directory)")


class _HTTPServer(ThreadingHTTPServer):
    """The threading server with its family chosen by :func:`listen_address` and a failing
    request logged as one line (the standard one prints a traceback to stderr)."""

    request_queue_size = 128  # connections the kernel holds before accept (a burst)

    def __init__(self, family: int, address: tuple, handler) -> None:
        self.address_family = family
        super().__init__(address, handler)

    def server_bind(self) -> None:
        if self.address_family == socket.AF_INET6:  # "::": IPv4 clients too where allowed
            with contextlib.suppress(OSError):
                self.socket.setsockopt(socket.IPPROTO_IPV6, socket.IPV6_V6ONLY, 0)
        super().server_bind()

    def handle_error(self, request, client_address) -> None:
        exc = sys.exc_info()[1]
        _LOG.warning("povsky view: a request from %s failed: %s: %s", client_address[0],
                     type(exc).__name__, exc)


def _static_files() -> dict[str, Path]:
    """The page's own files: regular files directly in ``static/``, no symlinks."""
    out = {}
    for p in sorted(STATIC.iterdir()):
        if p.is_file() and not p.is_symlink() and _NAME.match(p.name):
            out[p.name] = p
    return out


def _flag(query: dict, name: str, default: bool = True) -> bool:
    v = query.get(name)
    return default if v is None else v.lower() not in ("0", "false", "off", "no")


def _number(query: dict, name: str, default: float, lo: float, hi: float) -> float:
    raw = query.get(name)
    if raw is None:
        return default
    try:
        v = float(raw)
    except ValueError:
        v = float("nan")
    if not lo <= v <= hi:
        raise RefusedError(400, f"{name}={raw!r}: expected a number from {lo:g} to {hi:g}")
    return v


class ViewServer:
    """The server for one :class:`ViewScene`; :meth:`start` serves in a thread, or
    :meth:`serve` in the calling one until :meth:`close` (or Ctrl-C / SIGTERM there)."""

    def __init__(self, scene: ViewScene, renders: SunRenders, *, host: str = "127.0.0.1",
                 port: int = 0, defaults: dict | None = None,
                 allow_remote_renders: bool = False, tables: DayTables | None = None,
                 extensions: Extensions | None = None) -> None:
        self.scene = scene
        self.renders = renders
        self.extensions = extensions or Extensions(None)
        self.defaults = dict(defaults or {})
        self.allow_remote_renders = bool(allow_remote_renders)
        self.tables = tables or DayTables()
        self.static = _static_files()
        self.requests = 0
        handler = type("Handler", (_Handler,), {"view": self})
        family, address = listen_address(host, int(port))
        try:
            self.httpd = _HTTPServer(family, address, handler)
        except OSError as exc:
            reason = exc.strerror or str(exc)
            if exc.errno == errno.EADDRNOTAVAIL:
                raise ParameterError("host", f"{host!r}: not an address of this machine "
                                     f"({reason}); give one of its addresses (127.0.0.1: "
                                     "only this machine, 0.0.0.0: every network)") from None
            raise ParameterError("port", f"{port}: cannot listen on {host}:{port}: {reason}; "
                                 "give another port (0: any free one)") from None
        self.httpd.daemon_threads = True
        self.host, self.port = self.httpd.server_address[:2]
        self.loopback = is_local(str(self.host))
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in str(self.host) else self.host
        return f"http://{host}:{self.port}/"

    def start(self) -> ViewServer:
        self._thread = threading.Thread(target=self.httpd.serve_forever, name="povsky-view",
                                        daemon=True)
        self._thread.start()
        return self

    def serve(self) -> None:
        self.httpd.serve_forever()

    def close(self) -> None:
        """Stop serving, stop a render in progress, free the port."""
        if self._thread is not None:
            self.httpd.shutdown()
            self._thread.join(10)
        self.httpd.server_close()
        self.renders.close()
        self.extensions.close()

    # -- requests ----------------------------------------------------------------------------
    def route(self, method: str, raw_path: str, host: str | None,
              client: str | None = "127.0.0.1") -> tuple[int, str, bytes]:
        """(status, content type, body) of a request from the address ``client``."""
        self.requests += 1
        if self.loopback and host is not None:
            name = host.rsplit(":", 1)[0].strip("[]").lower() if host else ""
            if name not in ("127.0.0.1", "localhost", "::1", str(self.host)):
                raise RefusedError(403, f"Host {host!r} refused: this server answers only to "
                               "localhost (start it with --host to serve others)")
        split = urlsplit(raw_path)
        path = split.path
        if "\\" in path or "\0" in unquote(path):
            raise RefusedError(400, "bad path")
        query = {k: v[-1] for k, v in parse_qs(split.query, keep_blank_values=True).items()}
        parts = path.split("/")[1:]
        if any(p in ("..", ".") or unquote(p) != p for p in parts) or "//" in path:
            raise RefusedError(404, f"{path}: not found")
        if method == "POST":
            if path == "/api/render":
                return self._json(self._render(query, start=True, client=client))
            if path == "/api/extend":
                return self._json(self._extend(query, start=True, client=client))
            raise RefusedError(405, f"{path}: POST not allowed")
        if path in ("/", "/index.html"):
            return self._file("index.html")
        if len(parts) == 2 and parts[0] == "static":
            return self._file(parts[1])
        if path == "/api/info":
            return self._json(self._info(client))
        if path == "/api/ping":
            return self._json({"ok": True})
        if path == "/api/day":
            return self._day(query)
        if path == "/api/frame":
            args = self._day_args(query)
            frame = self.scene.frame(time=self._time(query), **args)
            if not frame["own_sky"] and args["exact_sky"]:
                frame["sky_image"] = "/api/sky-image?" + split.query
            return self._json(frame)
        if path == "/api/sky-image":
            args = self._day_args(query)
            del args["with_sun"]
            img = self.scene.sky_image(time=self._time(query), **args)
            if img is None:
                raise RefusedError(404, "this frame has no exact seen sky of its own (the "
                                   "bake's sky, no escape pass, or no sky seen)")
            return 200, "application/octet-stream", arrays.encode(img, "<f4")
        if path == "/api/render":
            return self._json(self._render(query, start=False))
        if path == "/api/extend":
            return self._json(self._extend(query, start=False))
        if len(parts) == 3 and parts[0] == "data":
            return self._data(parts[1], parts[2])
        raise RefusedError(404, f"{path}: not found")

    def _file(self, name: str) -> tuple[int, str, bytes]:
        p = self.static.get(name)
        if p is None or not p.resolve().is_relative_to(STATIC):
            raise RefusedError(404, f"/static/{name}: not found")
        ctype = _TYPES.get(p.suffix) or mimetypes.guess_type(p.name)[0] or "text/plain"
        return 200, ctype + ("; charset=utf-8" if ctype.startswith("text") else ""), \
            p.read_bytes()

    @staticmethod
    def _json(data) -> tuple[int, str, bytes]:
        return 200, "application/json", json.dumps(data).encode()

    def _info(self, client: str | None) -> dict:
        return self.scene.info() | {"defaults": self.defaults,
                                    "renders": self.renders.enabled and self._may_render(client)}

    def _may_render(self, client: str | None) -> bool:
        return self.allow_remote_renders or is_local(client)

    def _day(self, query: dict) -> tuple[int, str, bytes]:
        """The day's table, as JSON, from :attr:`tables` (one computed at a time, cached)."""
        args = self._day_args(query)
        generation = self.scene.generation
        self.tables.drop_older(generation)
        key = (generation, *sorted(args.items()))
        body = self.tables.get(key, lambda: json.dumps(self.scene.day(**args)).encode())
        return 200, "application/json", body

    def _day_args(self, query: dict) -> dict:
        date = query.get("date") or self.defaults.get("date")
        if date is not None and not re.fullmatch(r"\d{4}-\d{2}-\d{2}", date):
            raise RefusedError(400, f"date={date!r}: expected YYYY-MM-DD")
        return {"date": date,
                "cloudiness": _number(query, "b", float(self.defaults.get("cloudiness", 1.0)),
                                      0, 1),
                "lamps_gain": _number(query, "lamps", 1.0, 0, 1e6),
                "with_sun": _flag(query, "sun"), "exact_sky": _flag(query, "sky"),
                "sky_colour": self._colour(query), "sky_model": self._cie(query)}

    def _cie(self, query: dict) -> str | None:
        """``cie=N`` (1-15; ``cie:N`` too) as ``"cie:N"``; empty: the bake's own sky."""
        raw = query.get("cie")
        if raw is None:
            return self.defaults.get("sky_model")
        if raw == "":
            return None
        number = raw[4:] if raw.lower().startswith("cie:") else raw
        if not (number.isdigit() and 1 <= int(number) <= 15):
            raise RefusedError(400, f"cie={raw!r}: expected a CIE general sky type 1 to 15 "
                               "(or empty: the bake's own sky)")
        return f"cie:{int(number)}"

    def _colour(self, query: dict) -> str:
        raw = query.get("colour") or self.defaults.get("sky_colour", "preetham")
        if raw not in SKY_COLOURS:
            raise RefusedError(400, f"colour={raw!r}: expected " + " or ".join(SKY_COLOURS))
        return raw

    @staticmethod
    def _time(query: dict) -> str:
        t = query.get("time", "")
        if not re.fullmatch(r"\d{1,2}:\d{2}", t):
            raise RefusedError(400, f"time={t!r}: expected HH:MM")
        return t

    def _render(self, query: dict, start: bool, client: str | None = None) -> dict:
        args = self._day_args(query)
        time = self._time(query)
        key = f"{args['date']} {time}"
        if not start:
            return self.renders.status(key) | {"key": key}
        if self.renders.enabled and not self._may_render(client):
            raise RefusedError(403, "renders asked for by other machines are refused: a render "
                          "writes into the bake directory (start povsky view with "
                          "--allow-remote-renders to let them)")
        sun, known = self.scene.sun_at(date=args["date"], time=time)
        if known:
            return {"state": "done", "key": key, "cached": True}
        return self.renders.request(key, sun) | {"key": key}

    def _extend(self, query: dict, start: bool, client: str | None = None) -> dict:
        """Queue (``start``) or tell the state of the extension of the bake to a day."""
        args = self._day_args(query)
        date = args["date"] or self.scene.timeline(step=60).date.isoformat()
        key = self.extensions.key(date, args["cloudiness"], args["sky_model"])
        if not start:
            return self.extensions.status(key) | {"key": key}
        if self.extensions.enabled and not self._may_render(client):
            raise RefusedError(403, "renders asked for by other machines are refused: a render "
                               "writes into the bake directory (start povsky view with "
                               "--allow-remote-renders to let them)")
        return self.extensions.request(date, args["cloudiness"], args["sky_model"]) | {
            "key": key}

    def _data(self, group: str, name: str) -> tuple[int, str, bytes]:
        scene = self.scene
        kind = "application/octet-stream"
        with scene.lock:
            if group == "layer" and name.isdigit() and int(name) < scene.layers.shape[0]:
                img = scene.layers[int(name)].reshape(scene.bake.height, scene.bake.width, 3)
                return 200, kind, arrays.encode(img, "<f2")
            if group == "escape" and name in ("direction", "tl2"):
                img = scene.escape_direction if name == "direction" else scene.escape_tl2
                if img is None:
                    raise RefusedError(404, "this bake has no escape pass (or its camera sees no "
                                   "sky)")
                return 200, kind, arrays.encode(
                    img.reshape(scene.bake.height, scene.bake.width, 3), "<f4")
            if group == "direct" and name in scene.direct_by_id:
                path = scene.direct_by_id[name].path
                if not path.resolve().is_relative_to(scene.path.resolve()):
                    raise RefusedError(403, f"direct-sun image {name}: its file resolves outside "
                                   f"the bake directory {scene.path}; refused")
        if group == "direct" and name in scene.direct_by_id:
            return 200, kind, arrays.encode(scene.direct_image(name), "<f2")
        raise RefusedError(404, f"/data/{group}/{name}: not found")


class _Handler(BaseHTTPRequestHandler):
    view: ViewServer
    server_version = "povsky-view"
    protocol_version = "HTTP/1.1"

    def log_message(self, format, *args) -> None:  # noqa: A002 - quiet: no access log
        pass

    _linger = False

    def _answer(self, method: str) -> None:
        extra: dict[str, str] = {}
        close = False
        try:
            length = body_length(self.headers)
            if length:  # read whole (and ignored): never parsed as a next request
                got = self.rfile.read(length)
                if len(got) < length:
                    raise RefusedError(400, f"the body ended after {len(got)} of its {length} "
                                  "bytes", close=True)
            status, ctype, body = self.view.route(method, self.path, self.headers.get("Host"),
                                                  self.client_address[0])
        except RefusedError as exc:
            status, ctype, body = exc.status, "application/json", json.dumps(
                {"error": str(exc)}).encode()
            extra, close = exc.headers, exc.close
        except PovskyError as exc:
            status, ctype, body = 409, "application/json", json.dumps(
                {"error": str(exc)}).encode()
        except Exception as exc:  # noqa: BLE001 - one request fails, the server goes on
            _LOG.warning("povsky view: %s %s failed: %s: %s", method, self.path[:200],
                         type(exc).__name__, exc)
            status, ctype = 500, "application/json"
            body = json.dumps({"error": f"internal error: {type(exc).__name__}: {exc}"}
                              ).encode()
        with contextlib.suppress(BrokenPipeError, ConnectionResetError):
            self.send_response(status)
            for name, value in extra.items():
                self.send_header(name, value)
            if close:  # what follows on this connection is not read
                self.send_header("Connection", "close")
                self._linger = True
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.send_header("X-Content-Type-Options", "nosniff")
            self.send_header("Content-Security-Policy",
                             "default-src 'self'; style-src 'self'; img-src 'self' data:")
            self.end_headers()
            if method != "HEAD":
                self.wfile.write(body)

    def do_GET(self) -> None:  # noqa: N802 - http.server's names
        self._answer("GET")

    def do_HEAD(self) -> None:  # noqa: N802
        self._answer("HEAD")

    def do_POST(self) -> None:  # noqa: N802
        self._answer("POST")

    def finish(self) -> None:
        """After a reply that closes the connection, a short lingering close: stop sending,
        read (and drop) what the client still sends, for a second at most, so that closing
        with unread bytes does not reset the connection before the client read the reply."""
        super().finish()
        if not self._linger:
            return
        with contextlib.suppress(OSError):
            self.connection.shutdown(socket.SHUT_WR)
            end, left = time.monotonic() + 1.0, 4 * 1024 * 1024
            while left > 0 and (wait := end - time.monotonic()) > 0:
                self.connection.settimeout(wait)
                chunk = self.connection.recv(65536)
                if not chunk:
                    break
                left -= len(chunk)
