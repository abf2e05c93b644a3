"""Run by Debian's armhf python3.11 under qemu-arm: report, as one JSON line, what B1 finds there.

Imports every module of ``protocol`` and ``controller_b1`` and says which heavy packages that
pulled in (none may be), then round-trips one message of each type through the codec. The
hardware backend's driver modules need their device libraries (pymavlink, brping, pyserial),
which only a hardware release ships: without them they are listed as skipped, not imported.
"""

from __future__ import annotations

import array
import importlib
import json
import pkgutil
import platform
import sys


def import_b1_modules() -> list[str]:
    names = []
    for package_name in ("protocol", "controller_b1"):
        package = importlib.import_module(package_name)
        names.append(package_name)
        for info in pkgutil.walk_packages(package.__path__, package_name + "."):
            if info.name.endswith("__main__"):
                continue
            try:
                importlib.import_module(info.name)
            except ModuleNotFoundError as exc:
                device = (exc.name or "").split(".")[0] in DEVICE_LIBRARIES
                if not (info.name.startswith("controller_b1.hardware.") and device):
                    raise
                SKIPPED.append(info.name)
                continue
            names.append(info.name)
    return names


DEVICE_LIBRARIES = ("brping", "pymavlink", "serial")
SKIPPED: list[str] = []
"""Driver modules left out for want of their device library."""


def round_trips() -> dict[str, bool]:
    import protocol

    f32 = protocol.float32_array
    messages = [
        protocol.Hello(1, 10, "b1", 1.0, 2.0, 15.0, 360, 30.0),
        protocol.Welcome(2, 11, 1, {"tau_low": 100.0}),
        protocol.Ranges(3, 12, 20.0, 4.0, 359.5, 15.0, f32([0.0, 1.5, 359.0]), f32([2.5, 16.0, 0])),
        protocol.Decide(4, 13, 20.0, 4.0, 0.0, 20.0, 74.0, 0.8, True),
        protocol.Heading(
            5, 14, 4, 267.5, "avoiding", 812.0, f32([0.0] * 4), b"\x00\x01\x01\x00", b"\x00" * 4
        ),
        protocol.Heading(6, 15, 4, None, "blocked", 90.0),
        protocol.Heartbeat(7, 16),
        protocol.Error(8, 17, None, "bad_frame", "not msgpack"),
    ]
    results = {}
    for message in messages:
        decoded = protocol.decode(protocol.encode(message))
        results[type(message).__name__ + str(message.seq)] = decoded == message
    return results


def main() -> None:
    imported = import_b1_modules()
    heavy = sorted(
        name for name in sys.modules if name.split(".")[0] in ("numpy", "numba", "sim", "llvmlite")
    )
    import msgpack
    import zmq

    after_b1 = {"heavy": heavy, "modules": len(imported), "skipped": SKIPPED}
    import numpy

    report = {
        "machine": platform.machine(),
        "python": platform.python_version(),
        "msgpack": ".".join(map(str, msgpack.version)),
        "pyzmq": zmq.pyzmq_version(),
        "numpy": numpy.__version__,
        "b1": after_b1,
        "round_trips": round_trips(),
        "float32_itemsize": array.array("f").itemsize,
    }
    print(json.dumps(report, sort_keys=True))


if __name__ == "__main__":
    main()
