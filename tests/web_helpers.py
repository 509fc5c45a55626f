"""Starting ScatterLab's web apps as a user would (``python -m scatterlab …``) for the browser tests."""

import contextlib
import signal
import socket
import subprocess
import sys
import time
import urllib.request


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@contextlib.contextmanager
def cli_server(*command: str, ready: str = "api/state", timeout_s: float = 180):
    """``scatterlab COMMAND… --port P`` until its ``ready`` URL answers; yields (process, base URL); Ctrl-C after."""
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "scatterlab", *command, "--port", str(port)], stderr=subprocess.PIPE,
                            text=True)
    url = f"http://127.0.0.1:{port}/"
    try:
        deadline = time.time() + timeout_s
        while True:
            try:
                urllib.request.urlopen(url + ready, timeout=2)
                break
            except OSError:
                if proc.poll() is not None:
                    raise RuntimeError(proc.stderr.read()) from None
                if time.time() > deadline:
                    raise TimeoutError(f"{' '.join(command)} did not answer within {timeout_s} s") from None
                time.sleep(0.5)
        yield proc, url
    finally:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            proc.wait(timeout=30)
