"""TCP on loopback that never holds up the world (fleet serve's MAVLink, the NMEA 0183
server): a listening socket bound with a message that names the option to move it, and the
clients of some listeners, each with an outbox (one that cannot keep up is dropped), accepted
and read without waiting."""

from __future__ import annotations

import errno
import selectors
import socket


class PortInUse(OSError):
    """A port a server would listen on is taken: the message names it and the option that
    moves it."""


def bind(sock: socket.socket, address: tuple[str, int], what: str, owner: str,
         option: str) -> None:
    """sock bound to address; else, with the socket closed, one line: "WHAT port HOST:PORT
    (OWNER) is in use; move it with OPTION" (PortInUse), or the system's reason in its
    place."""
    try:
        sock.bind(address)
    except OSError as exc:
        sock.close()
        where = f"{what} port {address[0]}:{address[1]} ({owner})"
        if exc.errno == errno.EADDRINUSE:
            raise PortInUse(f"{where} is in use; move it with {option}") from None
        raise OSError(f"{where}: {exc.strerror}; move it with {option}") from None


def listener(address: tuple[str, int], what: str, owner: str, option: str, backlog: int = 4,
             ) -> socket.socket:
    """A non-blocking TCP server socket listening on address (see bind)."""
    sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
    sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    bind(sock, address, what, owner, option)
    sock.listen(backlog)
    sock.setblocking(False)
    return sock


class TcpClients:
    """The clients of some listening sockets, on the caller's selector (each registered with
    ("tcp", tag, socket) as its data; tag: whatever the caller says of its listener)."""

    def __init__(self, sel: selectors.BaseSelector, outbox_max: int):
        """outbox_max: bytes a client may fall behind by before it is dropped."""
        self.sel, self.outbox_max = sel, outbox_max
        self.outbox: dict[socket.socket, bytearray] = {}
        self.tag: dict[socket.socket, object] = {}

    def accept(self, server: socket.socket, tag: object) -> socket.socket | None:
        """The next client waiting on server (None: none, or it went already)."""
        try:
            c, _ = server.accept()
        except OSError:
            return None
        c.setblocking(False)
        self.outbox[c], self.tag[c] = bytearray(), tag
        self.sel.register(c, selectors.EVENT_READ, ("tcp", tag, c))
        return c

    def of(self, tag: object) -> list[socket.socket]:
        """The clients of the listener tagged so, oldest first."""
        return [c for c, t in self.tag.items() if t == tag]

    def send(self, c: socket.socket, data: bytes) -> None:
        """data to client c, what it cannot take now kept for later (c dropped past
        outbox_max, or when it has gone)."""
        box = self.outbox.get(c)
        if box is None:
            return
        box += data
        try:
            del box[:c.send(box)]
        except BlockingIOError:
            pass
        except OSError:
            self.drop(c)
            return
        if len(box) > self.outbox_max:
            self.drop(c)

    def recv(self, c: socket.socket, size: int = 65536) -> bytes | None:
        """What client c sent (None: nothing now; b"": it has gone, and is dropped)."""
        try:
            data = c.recv(size)
        except BlockingIOError:
            return None
        except OSError:
            data = b""
        if not data:
            self.drop(c)
        return data

    def drop(self, c: socket.socket) -> None:
        self.outbox.pop(c, None)
        self.tag.pop(c, None)
        try:
            self.sel.unregister(c)
        except (KeyError, ValueError):
            pass
        c.close()

    def close(self) -> None:
        for c in list(self.outbox):
            self.drop(c)
