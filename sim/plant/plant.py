"""The plant: a :class:`sim.backend.SimBackend` stepped on the wall clock, with the simulated
autopilot on a TCP server (any number of clients, each with its own MAVLink parser) and the
simulated Ping1D on a UDP socket (answering whoever asked) and, optionally, a pty (the serial
path: a symlink at ``pty_link`` points at the pty's device).

Time runs at ``speedup`` times the wall clock's pace (1: real time). B1's hardware backend keeps
the autopilot's clock (``time_boot_ms``), so it follows. A plant that cannot keep up (a loaded
host) runs slower instead of jumping: it never integrates more than ``MAX_CATCH_UP_S`` at once.
``close()`` writes the simulator's truth records (``truth.json``, ``truth_track.csv``,
``sim.json``) into ``out_dir``, which is what scores a HIL run.
"""

from __future__ import annotations

import contextlib
import os
import select
import socket
import threading
import time
import tty
from pathlib import Path

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from sim.backend import SimBackend
from sim.plant.autopilot import ArduSubAutopilot
from sim.plant.ping import Ping1DDevice

STEP_S = 0.005
"""The loop's poll: answers within a few ms, as a device on a serial line would."""
MAX_CATCH_UP_S = 0.05
"""Simulated time integrated at most per loop turn (an autopilot streams at 10 to 50 Hz)."""


def parse_hostport(text: str, scheme: str) -> tuple[str, int]:
    """``scheme:HOST:PORT`` as (host, port); a ValueError names what is wrong."""
    kind, _, rest = text.partition(":")
    host, _, port = rest.rpartition(":")
    if kind != scheme or not host or not port.isdigit():
        raise ValueError(f"{text!r}: expected {scheme}:HOST:PORT")
    return host, int(port)


class Plant:
    def __init__(
        self,
        backend: SimBackend,
        mavlink_endpoint: str = "tcp:127.0.0.1:5760",
        ping_endpoint: str = "udp:127.0.0.1:9090",
        pty_link: str | None = None,
        speedup: float = 1.0,
    ) -> None:
        if not speedup > 0.0:
            raise ValueError(f"speedup: must be > 0, got {speedup}")
        self.speedup = speedup
        self.backend = backend
        self.autopilot = ArduSubAutopilot(
            backend.true_vehicle, backend.true_vehicle.state, backend.now_s
        )
        self.ping = Ping1DDevice(self._measure, backend.scenario.sonar.sound_speed_mps)
        self.tcp = socket.create_server(parse_hostport(mavlink_endpoint, "tcp"), reuse_port=False)
        self.tcp.setblocking(False)
        self.udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.udp.bind(parse_hostport(ping_endpoint, "udp"))
        self.udp.setblocking(False)
        self.clients: dict[socket.socket, mavlink.MAVLink] = {}
        self.pty_link = Path(pty_link) if pty_link else None
        self.pty: tuple[int, int] | None = None
        if self.pty_link is not None:
            self.plug_pty()
        self._pty_wanted: bool | None = None
        self.stopped = threading.Event()
        self._t0 = time.monotonic()

    @property
    def mavlink_port(self) -> int:
        return int(self.tcp.getsockname()[1])

    @property
    def ping_port(self) -> int:
        return int(self.udp.getsockname()[1])

    def ready_line(self) -> str:
        line = (
            f"READY mavlink=tcp:127.0.0.1:{self.mavlink_port} ping=udp:127.0.0.1:{self.ping_port}"
        )
        if self.pty_link is not None:
            line += f" pty={self.pty_link}"
        return line

    # --- the serial path ----------------------------------------------------------------------

    def request_pty(self, plugged: bool) -> None:
        """Plug or pull the serial cable from another thread: done by the plant's own loop at
        its next turn (the loop owns the pty's descriptors)."""
        self._pty_wanted = plugged

    def plug_pty(self) -> None:
        """A fresh pty behind ``pty_link`` (the cable plugged in)."""
        assert self.pty_link is not None
        master, slave = os.openpty()
        tty.setraw(slave)
        os.set_blocking(master, False)
        tmp = self.pty_link.with_name(self.pty_link.name + ".new")
        tmp.unlink(missing_ok=True)
        tmp.symlink_to(os.ttyname(slave))
        tmp.replace(self.pty_link)
        self.pty = (master, slave)

    def unplug_pty(self) -> None:
        """The cable pulled: the pty goes away, and with it the driver's open port."""
        if self.pty is not None:
            for fd in self.pty:
                with contextlib.suppress(OSError):
                    os.close(fd)
            self.pty = None
        if self.pty_link is not None:
            self.pty_link.unlink(missing_ok=True)

    # --- the loop -----------------------------------------------------------------------------

    def _measure(self) -> tuple[bool, float | None]:
        ping = self.backend.sonar.ping()
        return (False, None) if ping is None else (True, ping.range_m)

    def run(self) -> None:
        """Serve until :meth:`stop`."""
        while not self.stopped.is_set():
            self.step(STEP_S)

    def step(self, wait_s: float) -> None:
        wanted, self._pty_wanted = self._pty_wanted, None
        if wanted is not None and wanted != (self.pty is not None):
            self.plug_pty() if wanted else self.unplug_pty()
        readable = [self.tcp, self.udp, *self.clients]
        if self.pty is not None:
            readable.append(self.pty[0])
        ready, _, _ = select.select(readable, [], [], wait_s)
        for source in ready:
            if source is self.tcp:
                self._accept()
            elif source is self.udp:
                self._serve_udp()
            elif isinstance(source, int):
                self._serve_pty()
            else:
                self._serve_client(source)
        self.autopilot.fly()
        now = time.monotonic()
        behind = (now - self._t0) * self.speedup - self.backend.now_s()
        if behind > MAX_CATCH_UP_S:
            # Fell behind: take the clock on by the most allowed and run slower from here.
            self._t0 += (behind - MAX_CATCH_UP_S) / self.speedup
            behind = MAX_CATCH_UP_S
        if behind > 0:
            self.backend.advance(behind)
        out = self.autopilot.outgoing()
        if out:
            for client in list(self.clients):
                try:
                    client.sendall(out)
                except OSError:
                    self._drop(client)

    def _accept(self) -> None:
        with contextlib.suppress(BlockingIOError):
            client, _ = self.tcp.accept()
            client.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            parser = mavlink.MAVLink(None)
            parser.robust_parsing = True
            self.clients[client] = parser

    def _drop(self, client: socket.socket) -> None:
        self.clients.pop(client, None)
        client.close()

    def _serve_client(self, client: socket.socket) -> None:
        try:
            data = client.recv(65536)
        except OSError:
            data = b""
        if not data:
            self._drop(client)
            return
        parser = self.clients[client]
        try:
            messages = parser.parse_buffer(data) or []
        except mavlink.MAVError:
            messages = []
        for message in messages:
            if message.get_type() != "BAD_DATA":
                self.autopilot.handle(message)

    def _serve_udp(self) -> None:
        with contextlib.suppress(BlockingIOError, ConnectionError):
            while True:
                data, address = self.udp.recvfrom(4096)
                for reply in self.ping.receive(data):
                    self.udp.sendto(reply, address)

    def _serve_pty(self) -> None:
        if self.pty is None:
            return
        try:
            data = os.read(self.pty[0], 4096)
        except (BlockingIOError, OSError):
            return
        for reply in self.ping.receive(data):
            with contextlib.suppress(OSError):
                os.write(self.pty[0], reply)

    def stop(self) -> None:
        self.stopped.set()

    def close(self) -> None:
        """Close the endpoints and write the truth records."""
        for client in list(self.clients):
            self._drop(client)
        self.tcp.close()
        self.udp.close()
        self.unplug_pty()
        self.backend.close()
