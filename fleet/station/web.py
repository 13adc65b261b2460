"""HTTP and WebSocket on one loopback port, polled from the caller's loop (no threads).

The station's page and its scripts are served from fleet/station/page/ with plain GETs; a
GET of /ws upgrades to a WebSocket (the websockets package's sans-I/O protocol on our own
non-blocking sockets). Nothing here ever waits for a page: `poll(0)` takes what has arrived
and writes what each socket will take; a page whose unsent frames pass OUTBOX_MAX is skipped
(`frames_dropped`) until it has caught up, so a slow or closed page costs frames, not
simulation time. A message that is not a JSON object with a "type" is dropped and counted
(`messages_dropped`).
"""

from __future__ import annotations

import errno
import json
import selectors
import socket
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from websockets.datastructures import Headers
from websockets.frames import Frame, Opcode
from websockets.http11 import Request, Response
from websockets.server import ServerProtocol

PAGE_DIR = Path(__file__).with_name("page")
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
                 ".css": "text/css; charset=utf-8"}
OUTBOX_MAX = 1 << 20  # bytes a page may have unsent before its frames are skipped
MESSAGE_MAX = 64 * 1024  # a page's message larger than this closes its socket
READ_CHUNK = 65536


class Pace:
    """Due hz times a second of the wall clock, on average; never twice at once after a stall."""

    def __init__(self, hz: float):
        self.period, self.next = 1.0 / hz, 0.0

    def due(self, now: float) -> bool:
        if now < self.next:
            return False
        self.next += self.period
        if self.next <= now:
            self.next = now + self.period
        return True


class WebError(OSError):
    """The station's port cannot be had: the message says which and what to do."""


@dataclass(eq=False)
class Page:
    """One WebSocket client (a browser page or a script)."""

    number: int
    sock: socket.socket
    proto: ServerProtocol
    outbox: bytearray = field(default_factory=bytearray)
    open: bool = False  # upgraded to a WebSocket
    closing: bool = False  # close once the outbox is written
    frames_dropped: int = 0

    @property
    def name(self) -> str:
        return f"page {self.number}"


class WebServer:
    def __init__(self, address: tuple[str, int], on_open: Callable[[Page], None],
                 on_message: Callable[[Page, dict], None]):
        self.on_open, self.on_message = on_open, on_message
        self.files = {f"/{p.name}": (p.read_bytes(), CONTENT_TYPES[p.suffix])
                      for p in PAGE_DIR.iterdir() if p.suffix in CONTENT_TYPES}
        self.files["/"] = self.files["/station.html"]
        self.listener = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.listener.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.listener.bind(address)
        except OSError as exc:
            self.listener.close()
            if exc.errno == errno.EADDRINUSE:
                raise WebError(f"web port {address[0]}:{address[1]} is in use; "
                               "give another with --web HOST:PORT") from None
            raise
        self.listener.listen(16)
        self.listener.setblocking(False)
        self.address = self.listener.getsockname()
        self.sel = selectors.DefaultSelector()
        self.sel.register(self.listener, selectors.EVENT_READ, None)
        self.pages: dict[socket.socket, Page] = {}
        self.opened = 0
        self.messages_dropped = 0
        self.frames_dropped = 0

    # -- the loop's side ----------------------------------------------------------------------
    def poll(self, timeout_s: float = 0.0) -> None:
        """Take what has arrived (waiting at most timeout_s) and write what the sockets take."""
        for key, _ in self.sel.select(timeout_s):
            if key.data is None:
                self._accept()
            else:
                self._read(key.data)
        for page in list(self.pages.values()):
            self._flush(page)

    def send(self, page: Page, text: str) -> bool:
        """Queue one text frame for page; False (counted) when it is too far behind."""
        if not page.open or page.closing:
            return False
        if len(page.outbox) > OUTBOX_MAX:
            page.frames_dropped += 1
            self.frames_dropped += 1
            return False
        page.proto.send_text(text.encode())
        self._collect(page)
        return True

    def broadcast(self, text: str) -> None:
        for page in list(self.pages.values()):
            self.send(page, text)

    @property
    def open_pages(self) -> list[Page]:
        return [p for p in self.pages.values() if p.open and not p.closing]

    def close(self) -> None:
        for page in list(self.pages.values()):
            self._drop(page)
        self.sel.close()
        self.listener.close()

    # -- sockets ------------------------------------------------------------------------------
    def _accept(self) -> None:
        try:
            sock, _ = self.listener.accept()
        except BlockingIOError:
            return
        sock.setblocking(False)
        self.opened += 1
        page = Page(self.opened, sock, ServerProtocol(max_size=MESSAGE_MAX))
        self.pages[sock] = page
        self.sel.register(sock, selectors.EVENT_READ, page)

    def _read(self, page: Page) -> None:
        try:
            data = page.sock.recv(READ_CHUNK)
        except BlockingIOError:
            return
        except OSError:
            data = b""
        if not data:
            page.proto.receive_eof()
            self._drop(page)
            return
        page.proto.receive_data(data)
        for event in page.proto.events_received():
            if isinstance(event, Request):
                self._request(page, event)
            elif isinstance(event, Frame):
                self._frame(page, event)
        self._collect(page)

    def _request(self, page: Page, request: Request) -> None:
        path = request.path.split("?", 1)[0]
        if path == "/ws":
            response = page.proto.accept(request)
            page.proto.send_response(response)
            if response.status_code == 101:
                page.open = True
                self._collect(page)
                self.on_open(page)
            return
        body, kind = self.files.get(path, (b"not found\n", "text/plain; charset=utf-8"))
        status = (200, "OK") if path in self.files else (404, "Not Found")
        headers = Headers([("Content-Type", kind), ("Content-Length", str(len(body))),
                           ("Cache-Control", "no-store"), ("Connection", "close")])
        page.proto.send_response(Response(*status, headers, body))

    def _frame(self, page: Page, frame: Frame) -> None:
        if frame.opcode != Opcode.TEXT:
            if frame.opcode in (Opcode.BINARY, Opcode.CONT):
                self.messages_dropped += 1
            return
        try:
            message = json.loads(frame.data)
        except (UnicodeDecodeError, json.JSONDecodeError):
            message = None
        if not isinstance(message, dict) or not isinstance(message.get("type"), str):
            self.messages_dropped += 1
            return
        if not self.on_message(page, message):
            self.messages_dropped += 1

    def _collect(self, page: Page) -> None:
        for chunk in page.proto.data_to_send():
            if chunk:
                page.outbox += chunk
            else:
                page.closing = True

    def _flush(self, page: Page) -> None:
        if page.outbox:
            try:
                sent = page.sock.send(page.outbox)
            except BlockingIOError:
                sent = 0
            except OSError:
                self._drop(page)
                return
            del page.outbox[:sent]
        if page.closing and not page.outbox:
            self._drop(page)

    def _drop(self, page: Page) -> None:
        if self.pages.pop(page.sock, None) is None:
            return
        self.sel.unregister(page.sock)
        page.sock.close()
