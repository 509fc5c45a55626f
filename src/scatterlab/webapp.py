"""The local web apps' shared core (``scatterlab view``, ``scatterlab paint``): what a page in the user's
own browser may do, as Jupyter Server and TensorBoard promise for their local servers.

* **A token on every address, loopback included.** The printed URL carries it; the page's first load
  sets it as a cookie (HttpOnly, SameSite=Strict), which serves the page's own requests. Scripts give it
  as ``?token=`` or the ``X-ScatterLab-Token`` header. Tokens are compared in constant time.
  ``--no-token`` opts out, on loopback only, with a warning.
* **Host checks** (DNS rebinding): the ``Host`` header must name the address served — on loopback
  ``127.0.0.1``, ``localhost`` or ``[::1]``.
* **Origin checks** (cross-site requests): every state-changing request (not GET/HEAD/OPTIONS) and every
  WebSocket handshake needs a same-origin ``Origin``, or none and the token given explicitly (query or
  header: a cookie alone is what a foreign page's request would carry).
* Refusals are JSON errors with 401 (no or wrong token) or 403 (foreign Host or Origin); a
  :class:`ScatterLabError` is a 400 with its message, any other failure a 500 — a bad request never takes
  the server down. Request bodies are bounded; heavy work (renders, decodes, mesh processing) runs one job
  at a time through a :class:`WorkGate`, and a request that would wait behind too many others gets a 503
  with ``Retry-After`` at once instead of piling up. A client that disconnects cancels its request: a
  queued job never starts, and a job run through :func:`cancellable` stops at its next step. Each app
  documents the range of every numeric input as :class:`Limit` rows. Ctrl-C stops cleanly.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import secrets
import sys
import threading
from dataclasses import dataclass
from typing import AsyncIterator, Callable, Iterable
from urllib.parse import urlsplit

from scatterlab.errors import ScatterLabError
from scatterlab.extras import import_extra

web = import_extra("aiohttp.web", "web")

LOOPBACK = ("127.0.0.1", "localhost", "::1")
TOKEN_COOKIE = "scatterlab_token"
TOKEN_HEADER = "X-ScatterLab-Token"
#: Methods that only read: they never change a server's state.
SAFE_METHODS = ("GET", "HEAD", "OPTIONS")


def new_token(host: str, *, no_token: bool = False) -> str | None:
    """A fresh random token (128 bits), or None when ``no_token`` is asked for on loopback."""
    if not no_token:
        return secrets.token_urlsafe(16)
    if host not in LOOPBACK:
        raise ScatterLabError(f"--no-token is allowed on loopback only (127.0.0.1, localhost, ::1), not on {host}")
    print("scatterlab: warning: --no-token: any page open in this browser, and any program on this machine, can "
          "drive this server", file=sys.stderr)
    return None


def _hostname(authority: str) -> str:
    """The host name of a ``Host`` header or an origin's authority, without the port ('[::1]:80' → '::1')."""
    return (urlsplit(f"//{authority}").hostname or "").lower()


def guard(token: str | None, *, host: str = "127.0.0.1") -> Callable:
    """Middleware enforcing the token, the Host and the Origin checks above for a server on ``host``."""
    allowed_hosts = set(LOOPBACK) if host in LOOPBACK else {host.lower()}

    @web.middleware
    async def middleware(request: web.Request, handler):
        if _hostname(request.host) not in allowed_hosts:
            return _refuse(403, f"foreign Host header {request.host!r}: this server answers to "
                                f"{' or '.join(sorted(allowed_hosts))}")
        explicit = request.query.get("token") or request.headers.get(TOKEN_HEADER)
        given = explicit or request.cookies.get(TOKEN_COOKIE)
        if token is not None and not (given and secrets.compare_digest(given.encode(), token.encode())):
            return _refuse(401, "missing or wrong token: open the URL the server printed when it started")
        changes = request.method not in SAFE_METHODS or request.headers.get("Upgrade", "").lower() == "websocket"
        if changes:
            origin = request.headers.get("Origin")
            if origin is not None and origin != f"{request.scheme}://{request.host}":
                return _refuse(403, f"foreign Origin {origin!r}: state changes come from this server's own page")
            if origin is None and token is not None and not explicit:
                return _refuse(403, "a request without an Origin must give the token itself (?token= or the "
                                    f"{TOKEN_HEADER} header)")
        try:
            response = await handler(request)
        except ScatterLabError as exc:
            return web.json_response({"error": str(exc)}, status=400)
        except web.HTTPException:
            raise
        except Exception as exc:  # noqa: BLE001 - a bad request must never crash the server
            return web.json_response({"error": f"{type(exc).__name__}: {exc}"}, status=500)
        if token is not None and request.query.get("token") and isinstance(response, web.StreamResponse) \
                and not response.prepared:
            response.set_cookie(TOKEN_COOKIE, token, httponly=True, samesite="Strict", path="/")
        return response

    return middleware


def _refuse(status: int, message: str) -> web.Response:
    return web.json_response({"error": message}, status=status)


class WorkGate:
    """One heavy job at a time, at most ``waiting`` more queued; beyond that a 503 (JSON, ``Retry-After``)."""

    def __init__(self, waiting: int = 8) -> None:
        self.waiting = waiting
        self._lock = asyncio.Lock()
        self._queued = 0

    @contextlib.asynccontextmanager
    async def slot(self, what: str) -> AsyncIterator[None]:
        if self._lock.locked() and self._queued >= self.waiting:
            raise web.HTTPServiceUnavailable(
                text=json.dumps({"error": f"busy: {self._queued} requests already wait for {what}; retry shortly"}),
                content_type="application/json", headers={"Retry-After": "2"})
        self._queued += 1
        try:
            await self._lock.acquire()
        finally:
            self._queued -= 1
        try:
            yield
        finally:
            self._lock.release()


async def read_body(request: web.Request, limit: int, what: str) -> bytes:
    """The request's body, refused with a clear message beyond ``limit`` bytes (told before reading
    it when the request says its length)."""
    size = f"{limit / 2**20:g} MB" if limit >= 2**20 else f"{limit / 1024:g} kB"
    if request.content_length is not None and request.content_length > limit:
        raise ScatterLabError(f"{what} is larger than {size}")
    body = await request.read()
    if len(body) > limit:
        raise ScatterLabError(f"{what} is larger than {size}")
    return body


@dataclass(frozen=True)
class Limit:
    """The documented range of one numeric input of one endpoint (``low``/``high`` inclusive unless
    ``note`` says otherwise); each app lists its own from the constants its handlers check."""

    endpoint: str
    field: str
    low: float | int | str
    high: float | int | str
    unit: str = ""
    note: str = ""


#: The markers around an app manual's generated table of limits (``tools/web-limits.py`` writes it).
LIMITS_BEGIN, LIMITS_END = "<!-- limits: generated by tools/web-limits.py -->", "<!-- /limits -->"


def limits_table(limits: Iterable[Limit]) -> str:
    """The limits as a Markdown table (the block between :data:`LIMITS_BEGIN` and :data:`LIMITS_END` in the
    app's manual)."""
    number = lambda v: f"{v:,}" if isinstance(v, int) and not isinstance(v, bool) else f"{v:g}" \
        if isinstance(v, float) else str(v)  # noqa: E731
    rows = ["| endpoint | field | from | to | unit | note |", "|---|---|---|---|---|---|"]
    rows += [f"| `{l.endpoint}` | `{l.field}` | {number(l.low)} | {number(l.high)} | {l.unit} | {l.note} |"
             for l in limits]
    return "\n".join(rows) + "\n"


async def cancellable(job: Callable[[threading.Event], object]) -> object:
    """``job(cancelled)`` in a worker thread. When the request that awaits it is cancelled (its client went
    away), ``cancelled`` is set — a job that works in steps stops at the next — and the caller still waits
    for the thread to finish, so a :class:`WorkGate` slot is never released while its job runs."""
    cancelled = threading.Event()
    future = asyncio.get_running_loop().run_in_executor(None, job, cancelled)
    try:
        return await asyncio.shield(future)
    except asyncio.CancelledError:
        cancelled.set()
        with contextlib.suppress(Exception):
            await future
        raise


def run(app: web.Application, *, host: str, port: int, title: str, token: str | None) -> None:
    """Serve ``app`` until Ctrl-C, printing its address (with the token) to stderr."""
    url = f"http://{'[' + host + ']' if ':' in host else host}:{port}/" + (f"?token={token}" if token else "")
    print(f"{title} at {url}  (Ctrl-C to stop)", file=sys.stderr, flush=True)
    # a client that goes away cancels its request: a queued job never starts, a stepped one stops
    web.run_app(app, host=host, port=port, print=None, handle_signals=True, handler_cancellation=True)
