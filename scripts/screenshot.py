"""Captures a Rerun recording in the Rerun web viewer, in headless Chromium, once the page
has settled; for scripts/screenshots.

    python3 scripts/screenshot.py VIEWER_URL FILE.rrd OUT.png [--chromium PATH] [--size 1600x900]

VIEWER_URL is where a web viewer is hosted (`rerun --serve-web`); the recording is served
from here over HTTP, so that the viewer opens it as a file (with the blueprint inside it)
rather than as a live stream. The page is driven over the DevTools protocol on a pipe
(`--remote-debugging-pipe`, so the standard library suffices): loaded, then captured every
few seconds until two captures in a row are the same image of a drawn viewer (the viewer
has read the file, applied the blueprint and stopped redrawing; a loading or welcome page
is a much smaller image) or the time runs out. Every wait is bounded;
exit code 1 when the page never settles or Chromium fails.
"""

from __future__ import annotations

import argparse
import base64
import functools
import http.server
import json
import os
import select
import subprocess
import sys
import tempfile
import threading
import time
import urllib.parse


# A drawn viewer (scene, plots, text) is several hundred kB as PNG at 1600 x 900; its
# loading and welcome pages are under 60 kB.
DRAWN_BYTES = 150_000


class CorsHandler(http.server.SimpleHTTPRequestHandler):
    """Serves a directory to a page of another origin (the viewer's)."""

    def end_headers(self):
        self.send_header("Access-Control-Allow-Origin", "*")
        super().end_headers()

    def log_message(self, *args):
        pass


def serve(directory: str) -> http.server.ThreadingHTTPServer:
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), functools.partial(CorsHandler, directory=directory))
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


class Browser:
    def __init__(self, chromium: str, width: int, height: int, profile: str):
        to_chrome_r, self._to_chrome = os.pipe()
        self._from_chrome, from_chrome_w = os.pipe()

        def fds():
            # Chromium reads commands on fd 3 and writes answers on fd 4; copies first, so
            # that neither end is overwritten by the other's move.
            r, w = os.dup(to_chrome_r), os.dup(from_chrome_w)
            os.dup2(r, 3)
            os.dup2(w, 4)

        self.proc = subprocess.Popen(
            [
                chromium, "--headless=new", "--remote-debugging-pipe", "--no-sandbox",
                "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--hide-scrollbars",
                f"--window-size={width},{height}", f"--user-data-dir={profile}", "about:blank",
            ],
            preexec_fn=fds, pass_fds=(3, 4),
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        )
        os.close(to_chrome_r)
        os.close(from_chrome_w)
        self._next = 0
        self._buf = b""

    def call(self, method: str, params: dict | None = None, session: str | None = None, timeout: float = 30.0):
        self._next += 1
        msg = {"id": self._next, "method": method, "params": params or {}}
        if session:
            msg["sessionId"] = session
        os.write(self._to_chrome, json.dumps(msg).encode() + b"\0")
        deadline = time.monotonic() + timeout
        while True:
            while b"\0" in self._buf:
                raw, self._buf = self._buf.split(b"\0", 1)
                answer = json.loads(raw)
                if answer.get("id") == self._next:
                    if "error" in answer:
                        raise RuntimeError(f"{method}: {answer['error']}")
                    return answer.get("result", {})
            left = deadline - time.monotonic()
            if left <= 0:
                raise TimeoutError(f"{method}: no answer from Chromium within {timeout:.0f} s")
            ready, _, _ = select.select([self._from_chrome], [], [], left)
            if ready:
                chunk = os.read(self._from_chrome, 1 << 20)
                if not chunk:
                    raise RuntimeError(f"{method}: Chromium exited")
                self._buf += chunk

    def close(self):
        try:
            self.call("Browser.close", timeout=5)
        except Exception:
            pass
        try:
            self.proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            self.proc.wait()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("viewer")
    ap.add_argument("rrd")
    ap.add_argument("out")
    ap.add_argument("--chromium", default="chromium")
    ap.add_argument("--size", default="1600x900")
    ap.add_argument("--settle", type=float, default=15.0, help="seconds before the first capture")
    ap.add_argument("--every", type=float, default=4.0, help="seconds between captures")
    ap.add_argument("--timeout", type=float, default=120.0, help="seconds before giving up")
    a = ap.parse_args()
    width, height = (int(v) for v in a.size.lower().split("x"))
    rrd = os.path.abspath(a.rrd)
    with tempfile.TemporaryDirectory() as profile:
        # Chromium first: starting a process while another thread runs (the file server)
        # can deadlock the child.
        b = Browser(a.chromium, width, height, profile)
        server = serve(os.path.dirname(rrd))
        file_url = f"http://127.0.0.1:{server.server_address[1]}/{urllib.parse.quote(os.path.basename(rrd))}"
        url = f"{a.viewer.rstrip('/')}/?url={urllib.parse.quote(file_url, safe='')}&renderer=webgl"
        try:
            page = next(t for t in b.call("Target.getTargets")["targetInfos"] if t["type"] == "page")
            session = b.call("Target.attachToTarget", {"targetId": page["targetId"], "flatten": True})["sessionId"]
            b.call("Emulation.setDeviceMetricsOverride",
                   {"width": width, "height": height, "deviceScaleFactor": 1, "mobile": False}, session)
            b.call("Page.navigate", {"url": url}, session)
            start = time.monotonic()
            time.sleep(a.settle)
            last = None
            while True:
                png = base64.b64decode(b.call("Page.captureScreenshot", {"format": "png"}, session, timeout=60)["data"])
                if png == last and len(png) >= DRAWN_BYTES:
                    break
                last = png
                if time.monotonic() - start > a.timeout:
                    with open(a.out, "wb") as f:
                        f.write(png)
                    print(f"screenshot: {url} did not settle within {a.timeout:.0f} s; the last capture is in {a.out}",
                          file=sys.stderr)
                    return 1
                time.sleep(a.every)
        except (RuntimeError, TimeoutError, StopIteration) as e:
            print(f"screenshot: {e}", file=sys.stderr)
            return 1
        finally:
            b.close()
            server.shutdown()
    with open(a.out, "wb") as f:
        f.write(png)
    print(f"{a.out}: settled after {time.monotonic() - start:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
