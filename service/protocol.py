"""The HTTP protocol `armsynth serve` runs: uvicorn's h11 protocol, with a bound on the
time a request's headers take to arrive.

uvicorn closes an idle keep-alive connection, but a client that opens a connection (or
starts a request on one) and sends its headers a byte at a time holds it for as long as
it likes: forty such clients held a server's connections for a minute. Here a
connection whose request headers are not complete within ``header_timeout_s`` of its
opening, or of its previous response's end, is closed."""

from __future__ import annotations

import asyncio
from typing import Any

from uvicorn.protocols.http.h11_impl import H11Protocol


def headers_in_time(header_timeout_s: float) -> type[H11Protocol]:
    """The protocol class, closing connections whose headers take over
    ``header_timeout_s`` (s)."""

    class HeadersInTime(H11Protocol):
        _headers_due: asyncio.TimerHandle | None = None

        def connection_made(self, transport: Any) -> None:
            super().connection_made(transport)
            self._arm()

        def data_received(self, data: bytes) -> None:
            cycle = self.cycle
            super().data_received(data)
            if self.cycle is not cycle:  # a request's headers are in: it has its cycle
                self._disarm()

        def on_response_complete(self) -> None:
            super().on_response_complete()
            if not self.transport.is_closing():
                self._arm()  # the next request on this connection has the same bound

        def connection_lost(self, exc: Exception | None) -> None:
            self._disarm()
            super().connection_lost(exc)

        def _arm(self) -> None:
            self._disarm()
            self._headers_due = self.loop.call_later(header_timeout_s, self._too_slow)

        def _disarm(self) -> None:
            if self._headers_due is not None:
                self._headers_due.cancel()
                self._headers_due = None

        def _too_slow(self) -> None:
            self._headers_due = None
            if self.cycle is None or self.cycle.response_complete:  # waiting for headers
                self.transport.close()

    return HeadersInTime
