"""Serve the Rerun web viewer on loopback with a run loaded; screenshot it with headless Chromium.

    python examples/web_viewer_screenshot.py [--out docs/img/rerun_web.png] [--chromium chromium]

A short adverse run (numpy engine) streams into a gRPC sink of this process with the
default blueprint; ``rr.serve_web_viewer`` serves the viewer's WASM over HTTP and points
it at that sink. Chromium gets virtual time to fetch and start the WASM (software WebGL,
no GPU) before it takes the screenshot. Nothing leaves 127.0.0.1.
"""
from __future__ import annotations

import argparse
import http.server
import shutil
import socket
import subprocess
import tempfile
import threading
import time
import urllib.parse
from pathlib import Path

import rerun as rr

from pantotaichi.config import EngineConfig
from pantotaichi.engines import simulate
from pantotaichi.io.rerun_io import RerunLogger
from pantotaichi.model import InstanceSpec, Timeline, build_model

CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--enable-unsafe-swiftshader",
                  "--use-angle=swiftshader", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--hide-scrollbars"]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def serve_run(grpc_port: int, web_port: int):
    """Simulate into a served recording; returns the viewer URL and the logger.

    The gRPC server buffers the recording for viewers connecting later, and lives as long
    as the logger's recording stream: the caller keeps the logger until the screenshot.
    """
    model = build_model([InstanceSpec(speed=120 / 3.6, scenario="adverse")],
                        timeline=Timeline(t_end=3.6, window_start=3.2))
    logger = RerunLogger(model, "serve", grpc_port=grpc_port, recording_id="web-viewer-screenshot")
    simulate(model, engine="numpy", config=EngineConfig(dt=2e-4, snapshot_every=10), on_chunk=logger)
    logger.close()
    rr.serve_web_viewer(web_port=web_port, open_browser=False, connect_to=logger.url)
    return f"http://127.0.0.1:{web_port}/?url={urllib.parse.quote(logger.url, safe='')}", logger


def hold_page(viewer_url: str, hold_s: float) -> str:
    """Serve a page framing the viewer whose load event waits ``hold_s`` real seconds.

    ``--screenshot`` fires after the load event plus the virtual-time budget, but the WASM
    viewer compiles and fetches its data in real time after its own page has loaded; a
    hidden image that the server answers only after ``hold_s`` keeps the outer page loading
    (virtual time pauses while a fetch is pending) until the viewer has drawn its panels.
    """
    page = (f'<html><body style="margin:0;background:#000">'
            f'<iframe src="{viewer_url}" style="border:0;width:100vw;height:100vh"></iframe>'
            f'<img src="/hold.gif" style="display:none"></body></html>').encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self):
            if self.path.startswith("/hold"):
                time.sleep(hold_s)
            self.send_response(200)
            self.send_header("Content-Type", "text/html" if self.path == "/" else "image/gif")
            self.end_headers()
            self.wfile.write(page if self.path == "/" else b"GIF89a")

        def log_message(self, *args):   # keep stdout for the result line
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return f"http://127.0.0.1:{server.server_address[1]}/"


def screenshot(chromium: str, url: str, out: Path, size: str, budget_ms: int) -> None:
    with tempfile.TemporaryDirectory() as profile:
        cmd = [chromium, *CHROMIUM_FLAGS, f"--user-data-dir={profile}", f"--window-size={size}",
               f"--virtual-time-budget={budget_ms}", f"--screenshot={out.resolve()}", url]
        subprocess.run(cmd, check=True, timeout=180, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("docs/img/rerun_web.png"))
    ap.add_argument("--chromium", default=shutil.which("chromium") or "chromium")
    ap.add_argument("--window-size", default="1600,1000")
    ap.add_argument("--budget-ms", type=int, default=15000, help="virtual time after the page loaded")
    ap.add_argument("--hold-s", type=float, default=25.0, help="real seconds for the WASM viewer to start")
    args = ap.parse_args()
    url, logger = serve_run(free_port(), free_port())
    time.sleep(1.0)   # let the HTTP server thread start listening
    screenshot(args.chromium, hold_page(url, args.hold_s), args.out, args.window_size, args.budget_ms)
    print(f"{url} -> {args.out}")
    logger.stop()   # shuts the gRPC server down


if __name__ == "__main__":
    main()
