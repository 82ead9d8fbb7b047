"""The Foxglove WebSocket protocol under both of its names on one port.

foxglove-sdk's server (every release on PyPI, 0.5.0 to 0.30.3) accepts only the WebSocket subprotocol
``foxglove.sdk.v1`` and answers HTTP 400 to a client that asks for ``foxglove.websocket.v1``, the name
Foxglove Studio 1.48 (the last open-source release), Lichtblick and the other clients of
@foxglove/ws-protocol send. The two are the same protocol under two names (Foxglove's stated position;
Lichtblick and Flora added the new name and changed nothing else), and foxglove_bridge 3.x has the same
break with those clients. So :class:`CompatProxy` listens on the node's public port and relays each
connection byte for byte to the SDK server on a loopback port of its own, rewriting only the opening
handshake: ``Sec-WebSocket-Protocol: foxglove.websocket.v1`` becomes ``foxglove.sdk.v1`` on the way in,
and the server's answer is renamed back. A client that asks for ``foxglove.sdk.v1`` passes unchanged. The
frames themselves are not parsed; TCP's flow control reaches the SDK server, which drops the oldest data
messages of a client that reads too slowly (its per-client backlog), as it does for a direct client.

asyncio only; the proxy runs its own event loop in a daemon thread.
"""
from __future__ import annotations

import asyncio
import re
import threading
from typing import Optional, Tuple

OLD = "foxglove.websocket.v1"      # @foxglove/ws-protocol's name (Studio 1.48)
NEW = "foxglove.sdk.v1"            # foxglove-sdk's
MAX_HANDSHAKE = 64 * 1024
CHUNK = 64 * 1024
_PROTOCOL_LINE = re.compile(rb"^(sec-websocket-protocol[ \t]*:)(.*)$", re.I | re.M)


def rename_request(head: bytes) -> Tuple[bytes, bool]:
    """The client's handshake with OLD offered as NEW (when it does not offer NEW itself); True if renamed."""
    renamed = False

    def fix(m):
        nonlocal renamed
        offered = [t.strip() for t in m.group(2).decode("latin-1").split(",")]
        if OLD not in offered or NEW in offered:
            return m.group(0)
        renamed = True
        return m.group(1) + (" " + ", ".join(NEW if t == OLD else t for t in offered)).encode("latin-1")

    out = _PROTOCOL_LINE.sub(fix, head.replace(b"\r\n", b"\n")).replace(b"\n", b"\r\n")
    return out, renamed


def rename_response(head: bytes) -> bytes:
    """The server's answer with the NEW subprotocol it chose named OLD again."""
    def fix(m):
        chosen = m.group(2).decode("latin-1").strip()
        return m.group(1) + (" " + OLD).encode("latin-1") if chosen == NEW else m.group(0)

    return _PROTOCOL_LINE.sub(fix, head.replace(b"\r\n", b"\n")).replace(b"\n", b"\r\n")


async def _pipe(src: asyncio.StreamReader, dst: asyncio.StreamWriter) -> None:
    try:
        while True:
            chunk = await src.read(CHUNK)
            if not chunk:
                break
            dst.write(chunk)
            await dst.drain()
    except (ConnectionError, asyncio.IncompleteReadError):
        pass
    finally:
        try:
            dst.close()
        except RuntimeError:
            pass


class CompatProxy:
    """Listens on ``(host, port)`` (port 0: any free one, see ``port``) and relays to the WebSocket server at
    ``127.0.0.1:upstream_port`` as described above."""

    def __init__(self, host: str, port: int, upstream_port: int):
        self.host, self.requested_port, self.upstream_port = host, port, upstream_port
        self.port: Optional[int] = None
        self.connections = 0           # handshakes relayed
        self.renamed = 0               # of them, the ones that asked for OLD
        self._loop = asyncio.new_event_loop()
        self._server = None
        self._thread: Optional[threading.Thread] = None

    async def _handle(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        upstream = None
        try:
            head = await reader.readuntil(b"\r\n\r\n")
            head, renamed = rename_request(head)
            up_r, upstream = await asyncio.open_connection("127.0.0.1", self.upstream_port, limit=MAX_HANDSHAKE)
            upstream.write(head)
            await upstream.drain()
            answer = await up_r.readuntil(b"\r\n\r\n")
            writer.write(rename_response(answer) if renamed else answer)
            await writer.drain()
            self.connections += 1
            self.renamed += int(renamed)
            await asyncio.gather(_pipe(reader, upstream), _pipe(up_r, writer))
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, ConnectionError, OSError):
            pass
        finally:
            for w in (writer, upstream):
                if w is not None:
                    try:
                        w.close()
                    except RuntimeError:
                        pass

    def start(self) -> int:
        """Bind (OSError if the port is taken) and serve in a daemon thread; returns the bound port."""
        self._server = self._loop.run_until_complete(
            asyncio.start_server(self._handle, self.host, self.requested_port, limit=MAX_HANDSHAKE))
        self.port = self._server.sockets[0].getsockname()[1]
        self._thread = threading.Thread(target=self._loop.run_forever, name="ws-compat", daemon=True)
        self._thread.start()
        return self.port

    def stop(self) -> None:
        if self._thread is None:
            return

        def close():
            self._server.close()
            for task in asyncio.all_tasks(self._loop):      # the open connections' relays
                task.cancel()
            self._loop.call_soon(self._loop.stop)

        self._loop.call_soon_threadsafe(close)
        self._thread.join(timeout=5.0)
        self._thread = None
