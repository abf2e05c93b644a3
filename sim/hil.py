"""``auh-sil run SCENARIO --hil``: hardware in the loop. Three processes instead of two: the plant
(``python -m sim.plant``: the scenario's world, vehicle and sonar behind a simulated ArduSub on
MAVLink and a simulated Ping1D on ping-protocol), ``auh-b2``, and ``auh-b1`` with
``backend = "hardware"`` pointed at the plant's endpoints, flying the scenario's mission from a
mission file. The report and pictures are the SIL run's, scored on the plant's truth.

``--speedup N`` runs the plant N times faster than real time; B1's hardware backend keeps the
autopilot's clock and follows it. B1's wall-clock timeouts (a sounder request's 0.1 s) then
last N times longer in simulated time, so the sounder's fault time is scaled by N to match.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from controller_b1.config import HardwareConfig
from controller_b1.drivers import MissionSpec
from sim.processes import LoggedProcess, describe_exit, python_module
from sim.supervisor import ChildFailed, LineHook, Supervisor

if TYPE_CHECKING:
    from sim.display import Display
    from sim.sil import RunOptions

PLANT_READY = re.compile(r"READY mavlink=(\S+) ping=(\S+)")
PLANT_START_S = 30.0


def _point(point: tuple[float, float]) -> str:
    return f"[{point[0]!r}, {point[1]!r}]"


def mission_toml(spec: MissionSpec) -> str:
    """The scenario's mission as a mission file (``controller_b1.missionfile``)."""
    lines = [
        f"name = {spec.name!r}".replace("'", '"'),
        f"swath_m = {spec.swath_m!r}",
        f"overlap = {spec.overlap!r}",
        "area = [" + ", ".join(_point(p) for p in spec.area_points) + "]",
        f"start = {_point((spec.start_x_m, spec.start_y_m))}",
        f"start_heading_deg = {spec.start_heading_deg!r}",
    ]
    if spec.lane_heading_deg is not None:
        lines.append(f"lane_heading_deg = {spec.lane_heading_deg!r}")
    if spec.target is not None:
        lines.append(f"target = {_point(spec.target)}")
    for i, zone in enumerate(spec.nogo_zones):
        lines += ["", "[[nogo]]", f'name = "nogo-{i}"']
        lines.append("polygon = [" + ", ".join(_point(p) for p in zone) + "]")
    return "\n".join(lines) + "\n"


def b1_hil_toml(
    mission_path: Path,
    autopilot: str,
    sonar: str,
    max_yaw_rate_dps: float,
    speedup: float = 1.0,
    sonar_beam_width_deg: float = 0.0,
) -> str:
    """B1's config for a HIL run: the hardware backend on the plant, arming itself, told the
    plant's beam width (the scenario's, as a real vehicle's config says its sounder's)."""
    fault_s = min(5.0, HardwareConfig().sonar_fault_s * max(1.0, speedup))
    return (
        'backend = "hardware"\n'
        f'mission_file = "{mission_path}"\n'
        "\n[hardware]\n"
        f'autopilot = "{autopilot}"\n'
        f'sonar = "{sonar}"\n'
        "arm = true\n"
        f"max_yaw_rate_dps = {max_yaw_rate_dps!r}\n"
        f"sonar_fault_s = {fault_s!r}\n"
        f"sonar_beam_width_deg = {sonar_beam_width_deg!r}\n"
    )


def plant_command(options: RunOptions, scenario: str) -> list[str]:
    """``python -m sim.plant SCENARIO ...``; ``scenario`` as B1 would get it (a built-in name,
    or a file's absolute path)."""
    argv = python_module(
        "sim.plant",
        scenario,
        "--mavlink",
        "tcp:127.0.0.1:0",
        "--ping",
        "udp:127.0.0.1:0",
        "--out",
        str(options.out_dir),
    )
    if options.seed is not None:
        argv += ["--seed", str(options.seed)]
    if options.profile is not None:
        argv += ["--profile", options.profile]
    if options.speedup != 1.0:
        argv += ["--speedup", repr(options.speedup)]
    return argv


def b1_hil_command(options: RunOptions, config: Path, endpoint: str) -> list[str]:
    return [
        sys.executable,
        "-m",
        "controller_b1",
        "--config",
        str(config),
        "--connect",
        endpoint,
        "--plaintext",
        "--telemetry",
        str(options.out_dir),
        "--log-level",
        options.log_level,
    ]


def run_hil(
    options: RunOptions,
    display: Display,
    b2_command: Callable[[str, Path | None], list[str]],
    scenario_arg: str,
    on_line: LineHook | None = None,
) -> dict[str, Any]:
    """Fly one HIL mission and build its report and pictures (as ``sim.sil.run_mission``, which
    hands in how it starts B2 and names the scenario, so this module never imports it)."""
    from sim import load_scenario, report

    if options.sim_set:
        raise ValueError("--hil: --sim-set is not passed to the plant; use a scenario file")
    scenario = load_scenario(options.scenario, options.profile)
    out_dir = options.out_dir.resolve()
    out_dir.mkdir(parents=True, exist_ok=True)
    mission_path = out_dir / "mission.toml"
    mission_path.write_text(mission_toml(scenario.mission_spec()))
    plant = LoggedProcess(plant_command(options, scenario_arg), out_dir / "plant.log")
    try:
        ready = plant.wait_for(PLANT_READY, PLANT_START_S)
        autopilot, sonar = ready.group(1), ready.group(2)
        display.message(f"plant: autopilot {autopilot}, sonar {sonar}")
        config = out_dir / "b1-hil.toml"
        config.write_text(
            b1_hil_toml(
                mission_path,
                autopilot,
                sonar,
                scenario.vehicle.max_yaw_rate_dps,
                options.speedup,
                scenario.sonar.beam_width_deg,
            )
        )
        supervisor = Supervisor(
            lambda bind: b2_command(bind, options.b2_config),
            lambda endpoint: b1_hil_command(options, config, endpoint),
            out_dir,
            display,
            timeout_s=options.timeout_s,
            start_timeout_s=options.start_timeout_s,
            on_line=on_line,
        )
        outcome = supervisor.run()
    finally:
        plant.stop()
    if outcome.b1_returncode != 0:
        raise ChildFailed("b1", describe_exit(outcome.b1_returncode), outcome.b1_tail)
    run = report.load_run(out_dir)
    built, covered = report.score(
        run, scenario, wall_s=outcome.wall_s, b2_restarts=outcome.b2_restarts
    )
    built["hil"] = {"speedup": options.speedup}
    report.write_report(out_dir, built)
    if options.plots:
        from sim import plots

        plots.draw_all(out_dir, scenario, run, covered)
    return built
