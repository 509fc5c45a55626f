"""Starting ScatterLab's web apps as a user would (``python -m scatterlab …``) for the browser tests."""

import contextlib
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import urllib.request


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def api(url: str, path: str) -> str:
    """The address of ``path`` on the server whose printed URL (with its ``?token=``) is ``url``."""
    base, _, query = url.partition("?")
    return f"{base}{path}{'&' if '?' in path else '?'}{query}" if query else base + path


@contextlib.contextmanager
def cli_server(*command: str, ready: str = "api/state", timeout_s: float = 180):
    """``scatterlab COMMAND… --port P`` until its ``ready`` path answers; yields (process, the URL it printed,
    token included); Ctrl-C after. ``process.captured`` holds its stderr lines."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "scatterlab", *command, "--port", str(port)], stderr=subprocess.PIPE,
                            text=True)
    lines: queue.Queue = queue.Queue()
    proc.captured = []  # everything it writes to stderr (read by a thread, so the pipe never fills)

    def read() -> None:
        for line in proc.stderr:
            proc.captured.append(line)
            lines.put(line)

    proc.reader = threading.Thread(target=read, daemon=True)
    proc.reader.start()
    url, printed = None, []
    try:
        deadline = time.time() + timeout_s
        while True:
            while url is None and not lines.empty():
                printed.append(lines.get())
                found = re.search(r" at (http://\S+)", printed[-1])
                url = found.group(1) if found else None
            try:
                if url is None:
                    raise OSError("not started yet")
                urllib.request.urlopen(api(url, ready), timeout=2)
                break
            except OSError:
                if proc.poll() is not None:
                    time.sleep(0.5)  # the reader thread drains what is left
                    while not lines.empty():
                        printed.append(lines.get())
                    raise RuntimeError("".join(printed)) from None
                if time.time() > deadline:
                    raise TimeoutError(f"{' '.join(command)} did not answer within {timeout_s} s") from None
                time.sleep(0.5)
        yield proc, url
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)


async def assert_hostile_requests_are_refused(client, token: str, change: tuple[str, str], *, websocket: str | None):
    """What a foreign page, a DNS-rebinding name or a stranger on the machine cannot do to a server with
    ``token``: ``change`` is (method, path) of one of its state-changing requests, ``websocket`` its
    WebSocket path (if any). The refusals are JSON errors."""
    own = f"http://{client.server.host}:{client.server.port}"
    # no token, a wrong one, then the right one (query, header, and the cookie the page's first load sets)
    for path, status in (("/", 401), ("/api/state", 401), ("/api/state?token=wrong", 401),
                         (f"/api/state?token={token}", 200)):
        response = await client.get(path)
        assert response.status == status, (path, response.status)
        if status != 200:
            assert "token" in (await response.json())["error"]
    assert (await client.get("/api/state", headers={"X-ScatterLab-Token": token})).status == 200
    page = await client.get(f"/?token={token}")
    assert page.status == 200 and "HttpOnly" in page.headers["Set-Cookie"] and "SameSite=Strict" in page.headers["Set-Cookie"]
    assert (await client.get("/api/state")).status == 200  # the cookie now serves the page's own requests
    # DNS rebinding: a foreign Host is refused even with the token
    response = await client.get(f"/api/state?token={token}", headers={"Host": "evil.example:8000"})
    assert response.status == 403 and "Host" in (await response.json())["error"]
    # a state change from a foreign Origin, or with the cookie alone and no Origin
    method, path = change
    for headers in ({"Origin": "http://evil.example"}, {"Origin": "null"}, {}):
        response = await client.request(method, path, headers=headers, data=b"{}")
        assert response.status == 403, (headers, response.status)
        assert "Origin" in (await response.json())["error"]
    wrong_method = await client.get(path.split("?")[0] + f"?token={token}")  # a GET never changes state
    assert wrong_method.status == 405
    same_origin = await client.request(method, path, headers={"Origin": own}, data=b"{}")
    assert same_origin.status not in (401, 403)  # the page's own request passes the guard
    explicit = await client.request(method, f"{path}{'&' if '?' in path else '?'}token={token}", data=b"{}")
    assert explicit.status not in (401, 403)  # a script that gives the token itself passes too
    if websocket:
        import aiohttp

        with contextlib.suppress(aiohttp.WSServerHandshakeError):
            ws = await client.ws_connect(websocket, headers={"Origin": "http://evil.example"})
            await ws.close()
            raise AssertionError("a foreign Origin opened the WebSocket")
        response = await client.get(websocket, headers={"Origin": "http://evil.example", "Upgrade": "websocket",
                                                        "Connection": "Upgrade", "Sec-WebSocket-Version": "13",
                                                        "Sec-WebSocket-Key": "dGhlIHNhbXBsZSBub25jZQ=="})
        assert response.status == 403
        ws = await client.ws_connect(websocket, headers={"Origin": own})
        await ws.close()
