"""``auh-b1 --check``: validate the configuration and exit, binding, connecting and moving
nothing.

Checked: the config file (every key, by :func:`controller_b1.config.load_config`, with the
command line's overrides), the CURVE key files when the link is CURVE, the mission file when the
config names one (``mission_file``), and the backend: for ``sim`` its scenario is loaded and
checked; any other backend's module is imported and its factory looked up, but not called (a
real backend's factory opens its devices). Exit 0 when all of it holds, 2 (with the message
naming the file and key) when not.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

from controller_b1.config import B1Config
from controller_b1.drivers import BACKENDS, BackendError
from controller_b1.missionfile import load_mission_file
from protocol.security import client_curve

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
"""``auh-b1``'s exit codes: 0 done or stopped, 1 an unexpected fault, 2 a bad config, key file,
mission file or backend (before anything binds or connects)."""


def _backend_factory(name: str) -> str:
    """The backend's ``module:factory``, imported and found (not called)."""
    target = BACKENDS.get(name, name)
    module_name, _, factory_name = target.partition(":")
    if not factory_name:
        raise BackendError(f"backend {name!r}: unknown (known: {', '.join(sorted(BACKENDS))})")
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise BackendError(f"backend {name!r}: cannot import {module_name} ({exc})") from None
    if not callable(getattr(module, factory_name, None)):
        raise BackendError(f"backend {name!r}: {module_name} has no {factory_name}")
    return target


def check_config(config: B1Config, profile: str | None = None) -> list[str]:
    """What was checked, one line each. Raises ConfigError, KeyFileError or BackendError."""
    lines = [f"connect {config.connect}, security {config.security.mode}"]
    if config.security.mode == "curve":
        client_curve(config.security.secret_key, config.security.server_key)
        lines.append(f"keys: {config.security.secret_key}, {config.security.server_key}")
    mission_path = getattr(config, "mission_file", "")
    if mission_path:
        mission = load_mission_file(mission_path)
        datum = "no datum" if mission.datum is None else f"datum {mission.datum.projection}"
        lines.append(
            f"mission file {mission_path}: {mission.spec.name!r}, {len(mission.spec.area_points)}"
            f"-point area, {len(mission.nogo)} no-go zone(s), {datum}"
        )
    lines.append(f"backend {config.backend}: {_backend_factory(config.backend)}")
    if config.backend == "sim":
        # By name, as load_backend does: B1's own rooms never import the simulator statically.
        missions: Any = importlib.import_module("sim.missionrun")
        if missions.is_mission_file(config.scenario):
            scenario = missions.scenario_from_mission(config.scenario, profile=profile)
        else:
            scenario = importlib.import_module("sim.scenario").load_scenario(
                config.scenario, profile
            )
        lines.append(
            f"scenario {config.scenario}: {scenario.name!r}, "
            f"{len(scenario.world.obstacles)} obstacle(s), profile {scenario.profile}"
        )
    return lines


def run_check(config: B1Config, profile: str | None, source: str | None) -> int:
    """``auh-b1 --check``'s shell: print what holds, or the error; the exit status."""
    from controller_b1.config import ConfigError
    from protocol.security import KeyFileError

    name = source or "(defaults)"
    try:
        lines = check_config(config, profile)
    except (ConfigError, KeyFileError, BackendError, ValueError, OSError) as exc:
        print(f"auh-b1 ERROR check {name}: {exc}", file=sys.stderr)
        return EXIT_USAGE
    print(f"auh-b1 check {name}: OK")
    for line in lines:
        print(f"  {line}")
    return EXIT_OK
