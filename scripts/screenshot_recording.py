"""A screenshot of a Rerun recording in Rerun's web viewer, under headless Chromium.

    python scripts/screenshot_recording.py recordings/episode_0000.rrd docs/recording.png

It serves the file with ``rerun --serve-web`` and opens the viewer in ``chromium
--headless --screenshot``. Chromium shoots at the page's load event, before the viewer's
WebAssembly has started, so the viewer is opened inside a page whose load waits ``--wait``
seconds (an image that a local server sends late). Needs Debian's ``chromium`` (``apt-get
install chromium``) and the ``viewer`` extra. Renders with SwiftShader: no GPU needed.
"""

from __future__ import annotations

import argparse
import http.server
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path
from urllib.parse import quote

#: A 1x1 GIF, the late image.
PIXEL = (
    b"GIF89a\x01\x00\x01\x00\x80\x00\x00\x00\x00\x00\xff\xff\xff!\xf9\x04\x01\x00\x00\x00\x00,"
    b"\x00\x00\x00\x00\x01\x00\x01\x00\x00\x02\x02D\x01\x00;"
)


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def holding_page(viewer_url: str, wait_s: float) -> http.server.ThreadingHTTPServer:
    """A local server whose page frames ``viewer_url`` and finishes loading after ``wait_s``."""
    page = (
        '<html><body style="margin:0"><iframe src="' + viewer_url + '" style="border:0;'
        'width:100vw;height:100vh"></iframe><img src="/late" style="display:none"></body></html>'
    ).encode()

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:  # noqa: N802 - the http.server name
            body, kind = (PIXEL, "image/gif") if self.path == "/late" else (page, "text/html")
            if self.path == "/late":
                time.sleep(wait_s)
            self.send_response(200)
            self.send_header("Content-Type", kind)
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, *args: object) -> None:
            pass

    server = http.server.ThreadingHTTPServer(("127.0.0.1", free_port()), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server


def screenshot(
    recording: Path, out: Path, wait_s: float = 30.0, size: tuple[int, int] = (1600, 1000)
) -> Path:
    """Write a PNG of ``recording`` open in the web viewer to ``out``.

    Raises:
        FileNotFoundError: the recording, ``rerun`` or ``chromium`` is missing.
        RuntimeError: Chromium wrote no screenshot.
    """
    if not recording.is_file():
        raise FileNotFoundError(f"no recording {recording}")
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        raise FileNotFoundError("no chromium on PATH (Debian: apt-get install chromium)")
    rerun = Path(sys.executable).with_name("rerun")
    if not rerun.is_file():
        raise FileNotFoundError(f'no {rerun}: pip install -e ".[viewer]"')
    web, grpc = free_port(), free_port()
    viewer = subprocess.Popen(
        [
            str(rerun),
            "--serve-web",
            "--web-viewer-port",
            str(web),
            "--port",
            str(grpc),
            str(recording),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,  # `rerun` is a Python launcher of the real binary: stop both
    )
    server = None
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            with socket.socket() as probe:
                if probe.connect_ex(("127.0.0.1", web)) == 0:
                    break
            time.sleep(0.2)
        source = quote(f"rerun+http://127.0.0.1:{grpc}/relay", safe="")
        server = holding_page(f"http://127.0.0.1:{web}/?url={source}", wait_s)
        out.parent.mkdir(parents=True, exist_ok=True)
        out.unlink(missing_ok=True)
        subprocess.run(
            [
                browser,
                "--headless=new",
                "--no-sandbox",
                "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader",
                f"--window-size={size[0]},{size[1]}",
                f"--screenshot={out}",
                f"http://127.0.0.1:{server.server_address[1]}/",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            timeout=wait_s + 90,
            check=False,
        )
    finally:
        if server is not None:
            server.shutdown()
        os.killpg(viewer.pid, signal.SIGTERM)
        try:
            viewer.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(viewer.pid, signal.SIGKILL)
            viewer.wait()
    if not out.is_file():
        raise RuntimeError(f"chromium wrote no screenshot of {recording}")
    return out


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("recording", type=Path, help="an .rrd file")
    parser.add_argument("out", type=Path, help="the PNG to write")
    parser.add_argument(
        "--wait", type=float, default=30.0, help="seconds the viewer gets to start (default 30)"
    )
    args = parser.parse_args(argv)
    try:
        print(f"wrote {screenshot(args.recording, args.out, args.wait)}")
    except (FileNotFoundError, RuntimeError) as error:
        parser.error(str(error))


if __name__ == "__main__":
    main()
