"""A live flight on a free loopback port, and a small JSON client for its API."""

from __future__ import annotations

import json
import time
import urllib.error
import urllib.request
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import ucav_jsb
from ucav_jsb.live import LiveSession, serve

LIVE_SHORT = {
    "name": "live-short", "aircraft": "ucav", "duration_s": 4.0,
    "initial": {"altitude_m": 3000.0, "airspeed_mps": 180.0, "heading_deg": 0.0},
    "commands": {"pitch_deg": 2.0}, "sensors": {"seed": 4},
}


@contextmanager
def live_flight(scenario: dict[str, Any] = LIVE_SHORT, **kwargs: Any
                ) -> Iterator[tuple[LiveSession, str]]:
    """A started session and its server's URL; stopped and closed on the way out."""
    session = LiveSession(ucav_jsb.load_scenario(scenario), **kwargs)
    server = serve(session, "127.0.0.1", 0)
    session.start()
    try:
        yield session, server.url
    finally:
        session.stop()
        session.wait(60.0)
        server.close()


def call(url: str, path: str, body: Any = None, raw: bytes | None = None,
         method: str | None = None) -> tuple[int, dict[str, Any]]:
    """(status, JSON reply): GET for api/state, POST (JSON ``body`` or ``raw`` bytes) else."""
    data = raw if raw is not None else (None if body is None else json.dumps(body).encode())
    method = method or ("GET" if path.startswith("api/state") else "POST")
    req = urllib.request.Request(url + path, data=data if method == "POST" else None,
                                 method=method)
    if method == "POST" and data is None:
        req.data = b""
    try:
        with urllib.request.urlopen(req, timeout=30) as r:
            return r.status, json.load(r)
    except urllib.error.HTTPError as exc:
        return exc.code, json.load(exc)


def state(url: str, since_s: float | None = None) -> dict[str, Any]:
    status, st = call(url, "api/state" + ("" if since_s is None else f"?since={since_s}"))
    assert status == 200, st
    return st


def wait_until(pred, timeout_s: float = 30.0, what: str = "condition") -> None:
    end = time.monotonic() + timeout_s
    while not pred():
        if time.monotonic() > end:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.02)
