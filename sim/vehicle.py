"""AUH kinematics: surge along the heading and yaw, both rate-limited.

The AUH is a disk with several horizontal thrusters: it can hover, turn on the spot, and surge
along its heading. We model exactly that at the kinematic level, which is what the paper's
simulation assumes (it moves the vehicle step by step along its heading):

- surge speed follows the commanded speed (clipped to [0, max_speed_mps]) with at most
  ``accel_mps2`` of change per second, up or down;
- heading turns the shortest way towards the commanded heading at up to ``max_yaw_rate_dps``
  and stops exactly on it (no overshoot: the heading autopilot is taken as well tuned);
- an optional constant current (``current_east_mps``, ``current_north_mps``) adds drift to the
  position at all times, hovering included, as an unmodelled disturbance.

:func:`kinematics_step` is the pure core; :class:`SimVehicle` holds the state and implements
``controller_b1.drivers.Vehicle``. The backend calls :meth:`SimVehicle.step` at its fixed step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from controller_b1.drivers import VehicleState
from protocol.tomlconf import field
from sim.geometry import signed_diff_deg, wrap_deg


@dataclass(frozen=True)
class VehicleConfig:
    """The ``[vehicle]`` table of a scenario. Table 1 of the paper where it gives a value."""

    radius_m: float = field(1.0, min=0.0, min_exclusive=True)
    """Table 1 "diameter" 2 m: the disk that must not touch an obstacle."""
    max_speed_mps: float = field(0.8, min=0.0, min_exclusive=True, max=5.0)
    """Table 1 "velocity" 0.8 m/s: commands above it are clipped to it."""
    accel_mps2: float = field(0.2, min=0.0, min_exclusive=True, max=10.0)
    """Our choice (the paper gives none): 0 to 0.8 m/s in 4 s, and as fast to a stop (0.16 m
    of surge per 0.1 s step at most), plausible for a thruster-driven vehicle of this size."""
    max_yaw_rate_dps: float = field(30.0, min=0.0, min_exclusive=True, max=360.0)
    """Our choice (the paper gives none): 30 deg/s, so a 1 deg sweep step (Table 1 "angle step")
    takes 1/30 s, under one ping period, and a turn about 6 s."""
    current_east_mps: float = field(0.0, min=-2.0, max=2.0)
    """Constant current towards the east, m/s (a disturbance; 0 as in the paper)."""
    current_north_mps: float = field(0.0, min=-2.0, max=2.0)
    """Constant current towards the north, m/s (a disturbance; 0 as in the paper)."""


class Kinematics(NamedTuple):
    """The vehicle's state after a step: pose (world metres, heading deg), surge speed and the
    yaw rate of that step (deg/s, positive clockwise). A named tuple: built 50 times per
    simulated second, it must be cheap."""

    x_m: float
    y_m: float
    heading_deg: float
    speed_mps: float
    yaw_rate_dps: float


def kinematics_step(
    now: Kinematics,
    command_speed_mps: float,
    command_heading_deg: float,
    dt_s: float,
    config: VehicleConfig,
) -> Kinematics:
    """One integration step of ``dt_s`` seconds, at the backend's fixed step.

    Speed and heading move towards the command within the acceleration and yaw-rate limits;
    the position advances by the mean surge over the step along the mean heading (exact for a
    straight run, second order in a turn), plus the current's drift.
    """
    target_speed = min(max(command_speed_mps, 0.0), config.max_speed_mps)
    max_dv = config.accel_mps2 * dt_s
    dv = min(max(target_speed - now.speed_mps, -max_dv), max_dv)
    speed = now.speed_mps + dv
    max_turn = config.max_yaw_rate_dps * dt_s
    error = signed_diff_deg(command_heading_deg, now.heading_deg)
    turn = min(max(error, -max_turn), max_turn)
    mid = math.radians(now.heading_deg + 0.5 * turn)
    surge = 0.5 * (now.speed_mps + speed) * dt_s
    x = now.x_m + surge * math.sin(mid) + config.current_east_mps * dt_s
    y = now.y_m + surge * math.cos(mid) + config.current_north_mps * dt_s
    # Landing on the command itself (not heading + error) keeps a held heading bit-exact.
    heading = wrap_deg(command_heading_deg) if turn == error else wrap_deg(now.heading_deg + turn)
    return Kinematics(x, y, heading, speed, turn / dt_s)


class SimVehicle:
    """The simulated AUH, implementing ``controller_b1.drivers.Vehicle``.

    ``command`` and ``hold`` only set the set-points; the backend moves time on with
    :meth:`step`. Until the first command the vehicle hovers at its start pose.
    """

    def __init__(
        self, config: VehicleConfig, x_m: float, y_m: float, heading_deg: float, t_s: float = 0.0
    ) -> None:
        self.config = config
        self.max_speed_mps = config.max_speed_mps
        self.max_yaw_rate_dps = config.max_yaw_rate_dps
        self.radius_m = config.radius_m
        self._now = Kinematics(float(x_m), float(y_m), wrap_deg(heading_deg), 0.0, 0.0)
        self._t_s = float(t_s)
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg

    def place(self, x_m: float, y_m: float, heading_deg: float, t_s: float) -> None:
        """Put the vehicle, hovering, at a pose and time (a restarted B1 resuming a mission finds
        the vehicle where it left it)."""
        self._now = Kinematics(float(x_m), float(y_m), wrap_deg(heading_deg), 0.0, 0.0)
        self._t_s = float(t_s)
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg

    def state(self) -> VehicleState:
        """The current pose and rates (``speed_mps``: surge through the water, without the
        current's drift)."""
        k = self._now
        return VehicleState(self._t_s, k.x_m, k.y_m, k.heading_deg, k.speed_mps, k.yaw_rate_dps)

    def command(self, speed_mps: float, heading_deg: float) -> None:
        """Set surge speed (m/s, >= 0; above ``max_speed_mps`` is clipped) and heading (deg)."""
        if not (math.isfinite(speed_mps) and math.isfinite(heading_deg)):
            raise ValueError(
                f"command: speed and heading must be finite, got {speed_mps}, {heading_deg}"
            )
        if speed_mps < 0.0:
            raise ValueError(f"command: speed_mps must be >= 0, got {speed_mps}")
        self._command_speed_mps = float(speed_mps)
        self._command_heading_deg = wrap_deg(heading_deg)

    def hold(self) -> None:
        """Hover: stop (within the deceleration limit) and keep the present heading."""
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg

    def step(self, dt_s: float, t_s: float) -> Kinematics:
        """Integrate one fixed step of ``dt_s`` ending at backend time ``t_s``."""
        self._now = kinematics_step(
            self._now, self._command_speed_mps, self._command_heading_deg, dt_s, self.config
        )
        self._t_s = t_s
        return self._now

    @property
    def kinematics(self) -> Kinematics:
        return self._now
