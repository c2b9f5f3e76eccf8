"""The control API (JSON over HTTP) and the panel page, on the standard library's threading
HTTP server. Every request is answered from the session's snapshot or through its command
queue; no request touches the simulation itself.

    GET  /                 the panel (one self-contained page, no external script)
    GET  /api/state        the latest snapshot; ?since=<time_s> adds the history rows since
    POST /api/<command>    damage, clear, setpoints, turbulence, pause, resume, stop
"""

from __future__ import annotations

import json
import threading
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from typing import Any
from urllib.parse import parse_qs, urlsplit

from ucav_jsb.jsonsafe import jsonable
from ucav_jsb.live.commands import BODY_PATH, COMMANDS, CommandError
from ucav_jsb.live.session import FlightEnded, LiveSession

MAX_BODY_BYTES = 64 * 1024


def panel_html() -> bytes:
    return resources.files("ucav_jsb.live").joinpath("panel.html").read_bytes()


def _problems(problems) -> dict[str, Any]:
    n = len(problems)
    return {"error": f"{n} problem{'s' if n != 1 else ''}",
            "problems": [{"path": p.path, "message": p.message} for p in problems]}


class _Handler(BaseHTTPRequestHandler):
    server: LiveServer
    protocol_version = "HTTP/1.1"  # keep-alive: the panel polls at 25 Hz

    def log_message(self, format: str, *args: Any) -> None:
        # the library never prints; http.server would log every request to stderr
        pass

    def _send(self, status: int, body: bytes, content_type: str) -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status: int, obj: Any) -> None:
        self._send(status, json.dumps(jsonable(obj), allow_nan=False).encode(),
                   "application/json")

    def _error(self, status: int, message: str, path: str = BODY_PATH) -> None:
        self._json(status, {"error": message, "problems": [{"path": path, "message": message}]})

    def do_GET(self) -> None:
        url = urlsplit(self.path)
        if url.path in ("/", "/index.html"):
            self._send(HTTPStatus.OK, self.server.page, "text/html; charset=utf-8")
        elif url.path == "/api/state":
            since = parse_qs(url.query).get("since")
            since_s = None
            if since:
                try:
                    since_s = float(since[0])
                except ValueError:
                    self._error(HTTPStatus.BAD_REQUEST,
                                f"must be a number (got {since[0]!r})", "since")
                    return
            self._json(HTTPStatus.OK, self.server.session.state(since_s))
        elif url.path.startswith("/api/") and url.path[5:] in COMMANDS:
            self._error(HTTPStatus.METHOD_NOT_ALLOWED, f"{url.path} takes POST")
        else:
            self._error(HTTPStatus.NOT_FOUND, f"no such page {url.path}")

    def do_POST(self) -> None:
        path = urlsplit(self.path).path
        kind = path[5:] if path.startswith("/api/") else None
        n = int(self.headers.get("Content-Length") or 0)
        raw = self.rfile.read(n) if 0 < n <= MAX_BODY_BYTES else b""
        if kind not in COMMANDS:
            if path == "/api/state":
                self._error(HTTPStatus.METHOD_NOT_ALLOWED, "/api/state takes GET")
            else:
                self._error(HTTPStatus.NOT_FOUND, f"no such command {path}")
            return
        if n > MAX_BODY_BYTES:
            self._error(HTTPStatus.REQUEST_ENTITY_TOO_LARGE,
                        f"body larger than {MAX_BODY_BYTES} bytes")
            return
        body = None
        if raw.strip():
            try:
                body = json.loads(raw)
            except (UnicodeDecodeError, json.JSONDecodeError) as exc:
                self._error(HTTPStatus.BAD_REQUEST, f"not JSON: {exc}")
                return
        try:
            reply = self.server.session.submit(kind, body)
        except CommandError as exc:
            self._json(HTTPStatus.UNPROCESSABLE_ENTITY, _problems(exc.problems))
        except FlightEnded as exc:
            self._error(HTTPStatus.CONFLICT, str(exc))
        except TimeoutError as exc:
            self._error(HTTPStatus.SERVICE_UNAVAILABLE, str(exc))
        except ValueError as exc:  # refused by the simulation itself
            self._error(HTTPStatus.UNPROCESSABLE_ENTITY, str(exc))
        else:
            self._json(HTTPStatus.OK, {"ok": True, **reply})


class LiveServer(ThreadingHTTPServer):
    """The API and panel for one session, serving from a daemon thread once ``start``ed."""

    daemon_threads = True

    def __init__(self, session: LiveSession, host: str = "127.0.0.1", port: int = 8050):
        self.session = session
        self.page = panel_html()
        super().__init__((host, port), _Handler)
        self._thread: threading.Thread | None = None

    @property
    def url(self) -> str:
        host, port = self.server_address[:2]
        return f"http://{host}:{port}/"

    def start(self) -> LiveServer:
        self._thread = threading.Thread(target=self.serve_forever, name="ucav-jsb-live-http",
                                        daemon=True)
        self._thread.start()
        return self

    def close(self) -> None:
        if self._thread is not None:
            self.shutdown()
            self._thread.join()
        self.server_close()


def serve(session: LiveSession, host: str = "127.0.0.1", port: int = 8050) -> LiveServer:
    """Bind (raises OSError if the port is taken) and serve from a background thread."""
    return LiveServer(session, host, port).start()


__all__ = ["LiveServer", "serve", "panel_html", "MAX_BODY_BYTES"]
