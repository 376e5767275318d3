"""The ``povsky view`` server against a tester's findings: a bad ``Content-Length`` is a 400
without a traceback, a body over the limit a 413 that closes the connection (its rest never
parsed as a request), a body within it read whole, renders refused to other machines unless
``--allow-remote-renders`` (and the startup warning saying which), a bad ``--host`` named as
such, and a flood of day-table requests answered (200 or 503) in bounded time and memory."""

from __future__ import annotations

import http.client
import json
import logging
import re
import socket
import threading
import time

import pytest
from click.testing import CliRunner
from conftest import PLACE
from hypothesis import given, settings
from hypothesis import strategies as st

from povsky import api
from povsky.cli import main
from povsky.view.daytables import DayTables
from povsky.view.limits import MAX_BODY, RefusedError
from povsky.view.server import exposure_warning


@pytest.fixture(scope="module")
def served(day_bake):
    server = api.view(day_bake, wait=False, date=PLACE["date"])
    yield server
    server.close()


def _exchange(server, data: bytes, timeout: float = 20.0) -> tuple[bytes, bool]:
    """Send ``data`` on one connection; (everything received, whether the server closed it)."""
    sock = socket.create_connection(("127.0.0.1", server.port), timeout=timeout)
    try:
        sock.sendall(data)
        got = b""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            try:
                chunk = sock.recv(65536)
            except TimeoutError:
                return got, False
            if not chunk:
                return got, True
            got += chunk
        return got, False
    finally:
        sock.close()


def _responses(stream: bytes) -> list[tuple[int, dict, bytes]]:
    """The HTTP responses in ``stream``, in order: (status, headers, body)."""
    out = []
    while stream:
        head, sep, rest = stream.partition(b"\r\n\r\n")
        assert sep, stream[:200]
        lines = head.decode("latin-1").split("\r\n")
        status = int(lines[0].split()[1])
        headers = {k.strip().lower(): v.strip() for k, v in
                   (line.split(":", 1) for line in lines[1:])}
        n = int(headers.get("content-length", 0))
        out.append((status, headers, rest[:n]))
        stream = rest[n:]
    return out


def _request(method: str, path: str, headers: str = "", body: bytes = b"") -> bytes:
    return (f"{method} {path} HTTP/1.1\r\nHost: 127.0.0.1\r\n{headers}\r\n").encode() + body


INFO_CLOSE = _request("GET", "/api/info", "Connection: close\r\n")


@pytest.mark.parametrize("value", ["abc", "-5", "+5", "5_0", "1e3", " ", "9" * 30,
                                   str(MAX_BODY + 1)])
@pytest.mark.povray
def test_a_bad_content_length_is_a_short_reply_and_no_traceback(served, capfd, caplog, value):
    caplog.set_level(logging.DEBUG)
    data = _request("POST", "/api/render?time=15:00", f"Content-Length: {value}\r\n")
    got, closed = _exchange(served, data)
    (status, headers, body), = _responses(got)
    assert status == (413 if value.strip().isdigit() else 400), got[:300]
    assert "Content-Length" in json.loads(body)["error"] and len(body) < 300
    assert closed and headers.get("connection") == "close"
    out, err = capfd.readouterr()
    assert "Traceback" not in out + err and not [r for r in caplog.records if r.exc_info]


@pytest.mark.povray
def test_a_body_over_the_limit_is_413_and_its_rest_is_not_a_request(served):
    smuggled = _request("GET", "/api/info")
    body = b"x" * MAX_BODY + smuggled + b"y" * 30000  # the old server read only 64 KiB
    data = _request("POST", "/api/render?time=15:00", f"Content-Length: {len(body)}\r\n",
                    body) + INFO_CLOSE
    got, closed = _exchange(served, data)
    answers = _responses(got)
    assert [a[0] for a in answers] == [413], got[:300]
    assert "limit" in json.loads(answers[0][2])["error"] and closed


@pytest.mark.povray
@pytest.mark.parametrize("method", ["POST", "GET"])
def test_a_body_within_the_limit_is_read_whole(served, method):
    """One answer per request sent: the body (a request's text here) is never parsed."""
    smuggled = _request("GET", "/static/main.js")
    body = b"z" * 1000 + smuggled + b"z" * (MAX_BODY - 2000)
    first = "/api/render?time=15:00" if method == "POST" else "/api/info"
    data = _request(method, first, f"Content-Length: {len(body)}\r\n", body) + INFO_CLOSE
    got, closed = _exchange(served, data)
    answers = _responses(got)
    assert [a[0] for a in answers] == [200, 200], got[:300]
    assert [a[1]["content-type"] for a in answers] == ["application/json"] * 2
    assert json.loads(answers[1][2])["width"] == 64 and closed


@pytest.mark.povray
def test_renders_from_other_machines_are_refused_unless_allowed(served):
    remote = "192.0.2.7"  # TEST-NET: the route as a request from another machine sees it
    with pytest.raises(RefusedError) as info:
        served.route("POST", "/api/render?time=15:00", None, remote)
    assert info.value.status == 403 and "--allow-remote-renders" in str(info.value)
    assert served.route("GET", "/api/render?time=15:00", None, remote)[0] == 200  # its state
    assert json.loads(served.route("GET", "/api/info", None, remote)[2])["renders"] is False
    status, _, body = served.route("POST", "/api/render?time=15:00", None, "127.0.0.1")
    assert status == 200 and json.loads(body)["state"] == "done"  # a baked time: no render
    mapped = served.route("POST", "/api/render?time=15:00", None, "::ffff:127.0.0.1")
    assert mapped[0] == 200
    got, _ = _exchange(served, _request("POST", "/api/render?time=15:00",
                                        "Connection: close\r\n"))
    assert [a[0] for a in _responses(got)] == [200]  # over HTTP from 127.0.0.1
    served.allow_remote_renders = True
    try:
        status, _, body = served.route("POST", "/api/render?time=15:00", None, remote)
        assert status == 200 and json.loads(body)["state"] == "done"
        assert json.loads(served.route("GET", "/api/info", None, remote)[2])["renders"]
    finally:
        served.allow_remote_renders = False


def test_the_startup_warning_says_what_others_can_do():
    refused = exposure_warning("0.0.0.0", 8000, renders=True, allow_remote_renders=False)
    allowed = exposure_warning("0.0.0.0", 8000, renders=True, allow_remote_renders=True)
    off = exposure_warning("0.0.0.0", 8000, renders=False, allow_remote_renders=False)
    for text in (refused, allowed, off):
        assert "not only this machine" in text and "8000" in text
    assert "refused" in refused and "--allow-remote-renders" in refused
    assert "write into the bake" in allowed and "read-only" not in allowed
    assert "read-only" in off
    result = CliRunner().invoke(main, ["view", "--help"])
    assert "--allow-remote-renders" in result.output


@pytest.mark.povray
@pytest.mark.timeout(120)
@pytest.mark.parametrize("host", ["no-such-host.invalid", "192.0.2.1", "300.1.1.1"])
def test_a_bad_host_is_blamed_on_host(day_bake, host):
    result = CliRunner().invoke(main, ["view", str(day_bake), "--host", host,
                                       "--date", PLACE["date"]])
    assert result.exit_code != 0
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("povsky: error: --host"), result.output
    assert host in lines[0] and "--port" not in lines[0] and "Traceback" not in result.output


@pytest.mark.povray
def test_a_port_in_use_is_still_blamed_on_port(day_bake):
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen(1)
        port = busy.getsockname()[1]
        result = CliRunner().invoke(main, ["view", str(day_bake), "--port", str(port),
                                           "--date", PLACE["date"]])
    assert result.exit_code != 0
    assert result.output.startswith("povsky: error: --port"), result.output


def _get(port: int, path: str) -> tuple[int, dict, bytes, float]:
    t0 = time.monotonic()
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=60)
    try:
        conn.request("GET", path)
        r = conn.getresponse()
        return r.status, dict(r.getheaders()), r.read(), time.monotonic() - t0
    finally:
        conn.close()


@pytest.mark.povray
@pytest.mark.timeout(180)
def test_a_flood_of_day_tables_is_answered_in_bounded_time_and_memory(day_bake):
    cap = 400_000  # ~2 tables of this bake (~160 kB of JSON each)
    server = api.view(day_bake, wait=False, render=False, date=PLACE["date"])
    server.tables = DayTables(max_waiting=2, cache_bytes=cap, wait=20.0)
    try:
        answers: list[tuple[int, dict, bytes, float]] = []

        def ask(i: int) -> None:
            answers.append(_get(server.port, f"/api/day?date=2026-03-{i + 1:02d}&b=0.5"))

        threads = [threading.Thread(target=ask, args=(i,)) for i in range(30)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(90)
        assert len(answers) == 30  # every request answered, none timed out
        statuses = [a[0] for a in answers]
        assert set(statuses) <= {200, 503} and 200 in statuses and 503 in statuses
        assert max(a[3] for a in answers) < 60
        for status, headers, body, _ in answers:
            if status == 503:
                assert int(headers["Retry-After"]) >= 1 and json.loads(body)["error"]
            else:
                assert len(json.loads(body)["frames"]) > 50
        assert server.tables.computed == statuses.count(200)
        assert server.tables.peak_bytes <= cap and server.tables.size <= cap
        # the same table asked for at once: computed once
        before = server.tables.computed
        same: list[int] = []
        threads = [threading.Thread(target=lambda: same.append(
            _get(server.port, "/api/day?date=2026-05-05&b=0.5")[0])) for _ in range(8)]
        for t in threads:
            t.start()
        for t in threads:
            t.join(90)
        assert same == [200] * 8 and server.tables.computed == before + 1
        # asked again: from the cache
        assert _get(server.port, "/api/day?date=2026-05-05&b=0.5")[0] == 200
        assert server.tables.computed == before + 1
        server.scene.reload()  # a new direct-sun image: the cached tables are of the old bake
        assert _get(server.port, "/api/day?date=2026-05-05&b=0.5")[0] == 200
        assert server.tables.computed == before + 2 and server.tables.size <= cap
    finally:
        server.close()


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 6), st.integers(1, 500)), max_size=40),
       st.integers(1, 1200))
def test_the_day_table_cache_stays_within_its_bytes(asks, cap):
    tables = DayTables(cache_bytes=cap)
    for key, size in asks:
        body = tables.get(key, lambda size=size: b"x" * size)
        assert len(body) >= 1
        assert tables.size <= cap
        assert tables.size == sum(len(b) for b in tables._cache.values())
    assert tables.peak_bytes <= cap


def test_a_full_queue_is_a_503_with_retry_after():
    gate = threading.Event()
    tables = DayTables(max_waiting=1, wait=10.0)
    results: list[object] = []

    def slow() -> bytes:
        gate.wait(10)
        return b"{}"

    def ask(key: str) -> None:
        try:
            results.append(tables.get(key, slow))
        except RefusedError as exc:
            results.append(exc)

    first = threading.Thread(target=ask, args=("a",))
    first.start()
    deadline = time.monotonic() + 10
    while not tables._computing and time.monotonic() < deadline:
        time.sleep(0.01)
    second = threading.Thread(target=ask, args=("b",))  # waits its turn
    second.start()
    while len(tables._queue) < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    with pytest.raises(RefusedError) as info:
        tables.get("c", slow)
    assert info.value.status == 503 and int(info.value.headers["Retry-After"]) >= 1
    gate.set()
    first.join(10)
    second.join(10)
    assert results == [b"{}", b"{}"]
    assert re.search(r"ask again in \d+ s", str(info.value))
