"""``sss review OUTDIR --serve``: the review page served on 127.0.0.1, with every frame's own image
decoded from the video when shown (``GET frame/<k>.jpg``) and a button that saves the corrections
into ``review/corrections.yaml`` (``POST corrections``, checked with :mod:`sss.track.corrections`
first). Only this machine can reach it; it stops with Ctrl-C."""
from __future__ import annotations

import functools
import re
import threading
from http import HTTPStatus
from http.server import SimpleHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

from ..errors import InputError
from ..track.corrections import parse_corrections
from . import jpeg

HOST = "127.0.0.1"
FRAME = re.compile(r"^/frame/(\d+)\.jpg$")
#: the largest corrections file accepted, bytes
MAX_BODY = 1 << 20


class Handler(SimpleHTTPRequestHandler):
    """Static files of the review folder, index.html in serve mode, frames on demand, the corrections POST."""

    def __init__(self, *args, reviewdir: Path, source, lock: threading.Lock, **kwargs):
        self.reviewdir, self.source, self.lock = reviewdir, source, lock
        super().__init__(*args, directory=str(reviewdir), **kwargs)

    def log_message(self, format, *args):  # quiet: the command prints the address once
        pass

    def do_GET(self):
        path = self.path.split("?")[0]
        if path in ("/", "/index.html"):
            page = (self.reviewdir / "index.html").read_text(encoding="utf-8")
            return self._send(page.replace('"serve":false', '"serve":true', 1).encode(), "text/html; charset=utf-8")
        match = FRAME.match(path)
        if match:
            return self._frame(int(match.group(1)))
        return super().do_GET()

    def do_POST(self):
        if self.path != "/corrections":
            return self._send(b"unknown address", "text/plain", HTTPStatus.NOT_FOUND)
        size = int(self.headers.get("Content-Length") or 0)
        if size > MAX_BODY:
            return self._send(b"corrections file too large", "text/plain", HTTPStatus.REQUEST_ENTITY_TOO_LARGE)
        text = self.rfile.read(size).decode("utf-8", "replace")
        try:
            check(text)
        except InputError as exc:
            return self._send(str(exc).encode(), "text/plain; charset=utf-8", HTTPStatus.BAD_REQUEST)
        target = self.reviewdir / "corrections.yaml"
        target.write_text(text, encoding="utf-8")
        self._send(f"saved {target}".encode(), "text/plain; charset=utf-8")

    def _frame(self, k: int):
        with self.lock:  # one decoder at a time: the video is opened per request
            gray = self.source.frames([k])[0]
        if gray is None:
            return self._send(b"frame not readable", "text/plain", HTTPStatus.NOT_FOUND)
        self._send(jpeg(gray), "image/jpeg")

    def _send(self, body: bytes, kind: str, status=HTTPStatus.OK):
        self.send_response(status)
        self.send_header("Content-Type", kind)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.end_headers()
        self.wfile.write(body)


def check(text: str) -> None:
    """Raise InputError unless ``text`` is a corrections file :func:`parse_corrections` accepts."""
    import yaml

    try:
        entries = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise InputError(f"not YAML ({str(exc).splitlines()[0]})") from None
    parse_corrections(entries, "the corrections sent")


def make_server(reviewdir, source, port: int = 0) -> ThreadingHTTPServer:
    """A server of the review page in ``reviewdir`` on 127.0.0.1:``port`` (0: any free port), not
    started (``serve_forever``); ``source`` the run's frames (:class:`sss.plots.review_sheet.open_source`)."""
    reviewdir = Path(reviewdir)
    if not (reviewdir / "index.html").is_file():
        raise InputError(f"no review page in {reviewdir} (sss review writes index.html there)")
    handler = functools.partial(Handler, reviewdir=reviewdir, source=source, lock=threading.Lock())
    try:
        return ThreadingHTTPServer((HOST, port), handler)
    except OSError as exc:
        raise InputError(f"cannot serve on {HOST}:{port} ({exc.strerror or exc}); "
                         "give another port: --serve PORT") from None


def review_command(args) -> None:
    """``sss review``: the sheets, index and review page of the run ``args.run``, then (``--serve``) the page served."""
    from ..review import review

    index = review(args.run, args.outdir, args.limit, args.video, args.gap)
    print(f"wrote {index} and the review page {index.parent / 'index.html'}")
    if args.serve is not None:
        serve_run(args.run, index.parent, args.video, args.serve)


def serve_run(outdir, reviewdir, video=None, port: int = 0) -> None:
    """Serve the review page of the run in ``outdir`` (written into ``reviewdir``) until Ctrl-C, the
    frames read from ``video`` (default: the run's ``params["source"]``)."""
    from ..review import Run, run_frames

    serve(reviewdir, run_frames(Run.load(outdir), outdir, video), port)


def serve(reviewdir, source, port: int = 0) -> None:
    """Serve the review page until Ctrl-C, printing its address."""
    server = make_server(reviewdir, source, port)
    print(f"review page: http://{HOST}:{server.server_address[1]}/ (Ctrl-C stops)", flush=True)
    try:
        server.serve_forever()
    finally:
        server.server_close()
