"""B2, the avoider (Jetson Xavier NX, aarch64): certainty grid and numba VFH+ behind a ROUTER.

* :mod:`avoider_b2.grid`: the rolling certainty grid fed by pings.
* :mod:`avoider_b2.vfh`: VFH+ stages 1-4 as ``numba.njit(cache=True)`` kernels.
* :mod:`avoider_b2.reference`: the same stages in plain numpy (the check and the baseline).
* :class:`Avoider` (:mod:`avoider_b2.avoider`): one B1's grid and VFH+ state without sockets
  (``fuse(Ranges)``, ``decide(Decide)``).
* :func:`steer` with :meth:`VfhParams.matlab`: MATLAB ``controllerVFH``-compatible steering.
* :mod:`avoider_b2.session`: the sessions by client, bounded in count and idle time.
* :mod:`avoider_b2.service`: the ROUTER loop; :mod:`avoider_b2.main`: ``auh-b2``, its command.

The names below load on first use, so ``import avoider_b2.config`` (and a config error) stays
fast and free of numba.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Avoider": "avoider_b2.avoider",
    "Refused": "avoider_b2.avoider",
    "B2Config": "avoider_b2.config",
    "VfhParams": "avoider_b2.params",
    "SteerState": "avoider_b2.steering",
    "Steering": "avoider_b2.steering",
    "steer": "avoider_b2.steering",
    "CertaintyGrid": "avoider_b2.grid",
}

_SUBMODULES = (
    "avoider",
    "config",
    "grid",
    "main",
    "matlab",
    "params",
    "reference",
    "service",
    "session",
    "steering",
    "vfh",
)

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _SUBMODULES:
        return importlib.import_module(f"avoider_b2.{name}")
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'avoider_b2' has no attribute {name!r}")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value
    return value
