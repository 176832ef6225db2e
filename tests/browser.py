"""Debian's headless chromium driven over the DevTools protocol (a websocket; no extra package):
open a page, wait in real time until a script's condition holds, take a screenshot, and collect
what its console reported as errors and warnings. Under load a page that streams its scene over a
websocket draws later than chromium's virtual time assumes; waiting on the page itself does not
depend on that."""

import base64
import itertools
import json
import os
import signal
import subprocess
import time
import urllib.request

from websockets.sync.client import connect

from test_studio_remote import free_port


class Browser:
    """chromium, headless, WebGL in software, ``size`` = (width, height) [px]; a context manager."""

    def __init__(self, binary: str, profile, size=(1400, 900)):
        self.port = free_port()
        self.process = subprocess.Popen([binary, "--headless", "--no-sandbox", "--use-angle=swiftshader",
                                         "--enable-unsafe-swiftshader", f"--remote-debugging-port={self.port}",
                                         f"--user-data-dir={profile}", f"--window-size={size[0]},{size[1]}",
                                         "about:blank"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                        start_new_session=True)
        self.errors: list = []  #: what the page's console reported as errors, and its uncaught exceptions
        self.warnings: list = []  #: its warnings (a library's deprecation notices among them)
        self._ids = itertools.count(1)
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"http://127.0.0.1:{self.port}/json/list", timeout=2) as response:
                    pages = [target for target in json.load(response) if target["type"] == "page"]
                if pages:
                    break
            except OSError:
                pass
            if time.monotonic() > deadline:
                raise RuntimeError("chromium's DevTools did not answer")
            time.sleep(0.2)
        self.socket = connect(pages[0]["webSocketDebuggerUrl"], max_size=None)
        for domain in ("Page", "Runtime", "Log"):
            self.call(f"{domain}.enable")

    def call(self, method: str, **params):
        """One DevTools command's result; the console's events read meanwhile are kept."""
        ident = next(self._ids)
        self.socket.send(json.dumps({"id": ident, "method": method, "params": params}))
        while True:
            message = json.loads(self.socket.recv(timeout=120))
            if message.get("id") == ident:
                if "error" in message:
                    raise RuntimeError(f"{method}: {message['error']}")
                return message.get("result", {})
            self._note(message)

    def _note(self, message: dict) -> None:
        method, params = message.get("method"), message.get("params", {})
        if method == "Runtime.consoleAPICalled" and params.get("type") in ("error", "assert", "warning"):
            text = " ".join(str(arg.get("value", arg.get("description"))) for arg in params["args"])
            (self.warnings if params["type"] == "warning" else self.errors).append(text)
        elif method == "Runtime.exceptionThrown":
            details = params["exceptionDetails"]
            self.errors.append(details.get("exception", {}).get("description", details.get("text", "exception")))
        elif method == "Log.entryAdded" and params["entry"]["level"] in ("error", "warning"):
            (self.errors if params["entry"]["level"] == "error" else self.warnings).append(params["entry"]["text"])

    def open(self, url: str) -> None:
        self.call("Page.navigate", url=url)

    def until(self, expression: str, timeout: float = 60.0) -> bool:
        """Polls the page's ``expression`` (JavaScript) until it is true or ``timeout`` [s] passes."""
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            if self.call("Runtime.evaluate", expression=expression, returnByValue=True)["result"].get("value"):
                return True
            time.sleep(0.25)
        return False

    def screenshot(self, path) -> None:
        path.write_bytes(base64.b64decode(self.call("Page.captureScreenshot", format="png")["data"]))

    def close(self) -> None:
        try:
            self.socket.close()
        finally:  # chromium and its renderers, one process group
            os.killpg(self.process.pid, signal.SIGTERM)
            self.process.wait(10)

    def __enter__(self):
        return self

    def __exit__(self, *_exc):
        self.close()
