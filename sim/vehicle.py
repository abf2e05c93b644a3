"""AUH kinematics: surge along the heading and yaw, both rate-limited, and the water it moves in.

The AUH is a disk with several horizontal thrusters: it can hover, turn on the spot, and surge
along its heading. We model exactly that at the kinematic level, which is what the paper's
simulation assumes (it moves the vehicle step by step along its heading):

- surge speed follows the commanded speed (clipped to [0, max_speed_mps]) with at most
  ``accel_mps2`` of change per second, up or down;
- the heading autopilot, one of two models:

  - ``heading_time_constant_s = 0`` (the default, the paper's): the heading turns the shortest way
    towards the command at up to ``max_yaw_rate_dps`` and stops exactly on it (no overshoot);
  - ``heading_time_constant_s > 0``: a second-order response, heading error e and yaw rate r with
    e'' = -wn^2 e - 2 zeta wn e' (integrated exactly over each step, the command held), its damping
    ratio zeta from the step overshoot ``heading_overshoot_pct`` (Mp = exp(-pi zeta /
    sqrt(1 - zeta^2))) and its natural frequency from the envelope's time constant
    (tau = 1 / (zeta wn)); the yaw-rate limit still clips the rate;

- heading noise (``heading_noise_sd_deg``): the heading wanders about the autopilot's as a
  Gauss-Markov process of that standard deviation and correlation time ``heading_noise_time_s``
  (waves and thrusters the autopilot does not quite cancel); the vehicle moves and the sonar looks
  along the heading with the noise in it;
- the current, added to the position under way and, unless the vehicle keeps station
  (``hold_time_constant_s``), while it hovers: the constant
  ``current_east_mps``/``current_north_mps``, plus a drift of a speed drawn from the seed in
  [``current_speed_min_mps``, ``current_speed_max_mps``] towards ``current_direction_deg`` (drawn
  uniformly when absent), plus an optional slow Gauss-Markov variation of each component
  (``current_variation_sd_mps``, ``current_variation_time_s``).

:func:`kinematics_step` (the exact slew) and :func:`autopilot_step` (the second-order response)
are pure cores; :class:`SimVehicle` holds the state and the seeded streams
(:mod:`sim.streams`) and implements ``controller_b1.drivers.Vehicle``. The backend calls
:meth:`SimVehicle.step` at its fixed step. With every effect off the vehicle integrates exactly as
:func:`kinematics_step` always did and draws nothing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from controller_b1.drivers import VehicleState
from protocol.tomlconf import field
from sim import streams
from sim.geometry import signed_diff_deg, wrap_deg
from sim.streams import Draws


@dataclass(frozen=True)
class VehicleConfig:
    """The ``[vehicle]`` table of a scenario. Table 1 of the paper where it gives a value; every
    realistic effect is off by default (the ``realistic`` profile, :mod:`sim.profiles`, turns
    them on)."""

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
    heading_time_constant_s: float = field(0.0, min=0.0, max=60.0)
    """Time constant tau = 1 / (zeta wn) of the second-order heading response (its envelope; it
    settles to 2 % in about 4 tau). 0: the paper's exact slew, which stops on the command."""
    heading_overshoot_pct: float = field(0.0, min=0.0, max=60.0)
    """Peak overshoot of a small heading step, percent of the step (second-order model only);
    0 is critically damped."""
    heading_noise_sd_deg: float = field(0.0, min=0.0, max=10.0)
    """Standard deviation of the heading's wander about the autopilot's heading; 0 as in the
    paper."""
    heading_noise_time_s: float = field(2.0, min=0.0, min_exclusive=True, max=600.0)
    """Correlation time of that wander. Our choice: 2 s, wave and thruster periods."""
    current_speed_min_mps: float = field(0.0, min=0.0, max=2.0)
    """Lowest speed of the drawn current (drawn uniformly per run from the seed)."""
    current_speed_max_mps: float = field(0.0, min=0.0, max=2.0)
    """Highest speed of the drawn current; 0: no drawn current, as in the paper."""
    current_direction_deg: float | None = field(None, min=0.0, max=360.0)
    """Where the drawn current sets towards, clockwise from north; absent: drawn uniformly."""
    current_variation_sd_mps: float = field(0.0, min=0.0, max=1.0)
    """Standard deviation of the slow variation of each current component; 0: none."""
    current_variation_time_s: float = field(600.0, min=1.0, max=86400.0)
    """Correlation time of that variation."""
    hold_time_constant_s: float = field(0.0, min=0.0, max=600.0)
    """Station keeping: while the vehicle holds (commanded speed 0, as in every hover and
    sweep), its autopilot cancels the current's set over ground, which decays as
    exp(-t / T) from the moment the hold begins; under way the current sets it in full. 0: no
    station keeping, the current sets a hovering vehicle in full (still water in the paper
    makes this moot)."""

    def __post_init__(self) -> None:
        if self.current_speed_min_mps > self.current_speed_max_mps:
            raise ValueError(
                f"current_speed_min_mps: must be <= current_speed_max_mps "
                f"({self.current_speed_max_mps}), got {self.current_speed_min_mps}"
            )

    @property
    def second_order(self) -> bool:
        """Whether the heading follows the second-order model (else the exact slew)."""
        return self.heading_time_constant_s > 0.0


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
    current_mps: tuple[float, float] | None = None,
) -> Kinematics:
    """One integration step of ``dt_s`` seconds with the exact slew, at the backend's fixed step.

    Speed and heading move towards the command within the acceleration and yaw-rate limits;
    the position advances by the mean surge over the step along the mean heading (exact for a
    straight run, second order in a turn), plus the current's drift: ``current_mps`` (east,
    north), else the config's constant current.
    """
    speed = _surge(now.speed_mps, command_speed_mps, dt_s, config)
    max_turn = config.max_yaw_rate_dps * dt_s
    error = signed_diff_deg(command_heading_deg, now.heading_deg)
    turn = min(max(error, -max_turn), max_turn)
    east, north = (
        (config.current_east_mps, config.current_north_mps) if current_mps is None else current_mps
    )
    mid = math.radians(now.heading_deg + 0.5 * turn)
    surge = 0.5 * (now.speed_mps + speed) * dt_s
    x = now.x_m + surge * math.sin(mid) + east * dt_s
    y = now.y_m + surge * math.cos(mid) + north * dt_s
    # Landing on the command itself (not heading + error) keeps a held heading bit-exact.
    heading = wrap_deg(command_heading_deg) if turn == error else wrap_deg(now.heading_deg + turn)
    return Kinematics(x, y, heading, speed, turn / dt_s)


def _surge(speed_mps: float, command_speed_mps: float, dt_s: float, config: VehicleConfig) -> float:
    target = min(max(command_speed_mps, 0.0), config.max_speed_mps)
    max_dv = config.accel_mps2 * dt_s
    return speed_mps + min(max(target - speed_mps, -max_dv), max_dv)


def damping_ratio(overshoot_pct: float) -> float:
    """zeta of a second-order step response with peak overshoot ``overshoot_pct`` (0: 1)."""
    if overshoot_pct <= 0.0:
        return 1.0
    log_mp = math.log(overshoot_pct / 100.0)
    return -log_mp / math.sqrt(math.pi**2 + log_mp**2)


def transition_matrix(
    time_constant_s: float, overshoot_pct: float, dt_s: float
) -> tuple[float, float, float, float]:
    """exp(A dt) of the heading error dynamics x = (e, r), e' = -r, r' = wn^2 e - 2 zeta wn r
    (row-major), by its Taylor series: |A dt| is a few hundredths at the backend's step, so 30
    terms are exact to rounding."""
    zeta = damping_ratio(overshoot_pct)
    wn = 1.0 / (zeta * time_constant_s)
    a = (0.0, -dt_s, wn * wn * dt_s, -2.0 * zeta * wn * dt_s)
    total = [1.0, 0.0, 0.0, 1.0]
    term = [1.0, 0.0, 0.0, 1.0]
    for k in range(1, 30):
        term = [
            (term[0] * a[0] + term[1] * a[2]) / k,
            (term[0] * a[1] + term[1] * a[3]) / k,
            (term[2] * a[0] + term[3] * a[2]) / k,
            (term[2] * a[1] + term[3] * a[3]) / k,
        ]
        total = [t + u for t, u in zip(total, term, strict=True)]
    return total[0], total[1], total[2], total[3]


def autopilot_step(
    heading_deg: float,
    rate_dps: float,
    command_heading_deg: float,
    dt_s: float,
    phi: tuple[float, float, float, float],
    max_yaw_rate_dps: float,
) -> tuple[float, float]:
    """The second-order heading autopilot over one step: (heading, yaw rate) after ``dt_s`` with
    the command held, from the transition matrix ``phi`` (:func:`transition_matrix`); the rate
    and the step's turn are clipped to the yaw-rate limit. The error is taken the shortest way."""
    error = signed_diff_deg(command_heading_deg, heading_deg)
    new_error = phi[0] * error + phi[1] * rate_dps
    rate = phi[2] * error + phi[3] * rate_dps
    rate = min(max(rate, -max_yaw_rate_dps), max_yaw_rate_dps)
    max_turn = max_yaw_rate_dps * dt_s
    turn = min(max(error - new_error, -max_turn), max_turn)
    return wrap_deg(heading_deg + turn), rate


def gauss_markov(value: float, sd: float, decay: float, normal: float) -> float:
    """One step of a stationary first-order Gauss-Markov process of standard deviation ``sd``:
    ``decay`` = exp(-dt / T), ``normal`` a standard normal draw."""
    return value * decay + sd * math.sqrt(1.0 - decay * decay) * normal


class SimVehicle:
    """The simulated AUH, implementing ``controller_b1.drivers.Vehicle``.

    ``command`` and ``hold`` only set the set-points; the backend moves time on with
    :meth:`step`. Until the first command the vehicle hovers at its start pose. ``seed`` seeds
    the heading noise and the current (streams of :mod:`sim.streams`); an effect that is off
    draws nothing.
    """

    def __init__(
        self,
        config: VehicleConfig,
        x_m: float,
        y_m: float,
        heading_deg: float,
        t_s: float = 0.0,
        seed: int = 0,
    ) -> None:
        self.config = config
        self.max_speed_mps = config.max_speed_mps
        self.max_yaw_rate_dps = config.max_yaw_rate_dps
        self.radius_m = config.radius_m
        self._now = Kinematics(float(x_m), float(y_m), wrap_deg(heading_deg), 0.0, 0.0)
        self._t_s = float(t_s)
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg
        self._autopilot_deg = self._now.heading_deg
        self._rate_dps = 0.0
        self._wobble_deg = 0.0
        self._phi: dict[float, tuple[float, float, float, float]] = {}
        self._plain = not (config.second_order or config.heading_noise_sd_deg > 0.0)
        self.drawn_current_mps = (0.0, 0.0)
        """The drawn part of the current (east, north), m/s: constant over the run."""
        if config.current_speed_max_mps > 0.0:
            draw = streams.stream(seed, streams.CURRENT_DRAW)
            u_speed, u_direction = (float(u) for u in draw.random(2))
            speed = config.current_speed_min_mps + u_speed * (
                config.current_speed_max_mps - config.current_speed_min_mps
            )
            direction = config.current_direction_deg
            if direction is None:
                direction = 360.0 * u_direction
            rad = math.radians(direction)
            self.drawn_current_mps = (speed * math.sin(rad), speed * math.cos(rad))
        self._variation = (0.0, 0.0)
        self._variation_draws: Draws | None = None
        if config.current_variation_sd_mps > 0.0:
            rng = streams.stream(seed, streams.CURRENT_VARIATION)
            self._variation_draws = Draws(rng, normal=True)
        self._wobble_draws: Draws | None = None
        if config.heading_noise_sd_deg > 0.0:
            rng = streams.stream(seed, streams.HEADING_WOBBLE)
            self._wobble_draws = Draws(rng, normal=True)
        self._drifting = (
            self._variation_draws is not None
            or config.current_speed_max_mps > 0.0
            or (config.hold_time_constant_s > 0.0 and self.current_mps() != (0.0, 0.0))
        )
        self._exposure = 1.0
        """How much of the current sets the vehicle now: 1 under way, decaying while it holds
        station (``hold_time_constant_s``)."""

    def place(self, x_m: float, y_m: float, heading_deg: float, t_s: float) -> None:
        """Put the vehicle, hovering, at a pose and time (a restarted B1 resuming a mission finds
        the vehicle where it left it)."""
        self._now = Kinematics(float(x_m), float(y_m), wrap_deg(heading_deg), 0.0, 0.0)
        self._t_s = float(t_s)
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg
        self._autopilot_deg = self._now.heading_deg
        self._rate_dps = 0.0
        self._wobble_deg = 0.0
        self._exposure = 1.0

    def state(self) -> VehicleState:
        """The current true pose and rates (``speed_mps``: surge through the water, without the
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
        """Hover: stop (within the deceleration limit) and keep the autopilot's present heading
        (the true heading, noise aside)."""
        self._command_speed_mps = 0.0
        self._command_heading_deg = self._now.heading_deg if self._plain else self._autopilot_deg

    def current_mps(self) -> tuple[float, float]:
        """The current now (east, north), m/s: constant, drawn and varying parts together."""
        c = self.config
        return (
            c.current_east_mps + self.drawn_current_mps[0] + self._variation[0],
            c.current_north_mps + self.drawn_current_mps[1] + self._variation[1],
        )

    def step(self, dt_s: float, t_s: float) -> Kinematics:
        """Integrate one fixed step of ``dt_s`` ending at backend time ``t_s``."""
        current = None
        if self._drifting:
            if self._variation_draws is not None:
                decay = math.exp(-dt_s / self.config.current_variation_time_s)
                sd = self.config.current_variation_sd_mps
                e, n = self._variation
                self._variation = (
                    gauss_markov(e, sd, decay, self._variation_draws.next()),
                    gauss_markov(n, sd, decay, self._variation_draws.next()),
                )
            current = self._held(self.current_mps(), dt_s)
        if self._plain:
            self._now = kinematics_step(
                self._now,
                self._command_speed_mps,
                self._command_heading_deg,
                dt_s,
                self.config,
                current,
            )
        else:
            self._now = self._step_autopilot(dt_s, current or self.current_mps())
        self._t_s = t_s
        return self._now

    def _held(self, current: tuple[float, float], dt_s: float) -> tuple[float, float]:
        """The part of ``current`` that sets the vehicle over this step: all of it under way;
        while holding, what the autopilot's station keeping has not yet cancelled."""
        tau = self.config.hold_time_constant_s
        if tau <= 0.0:
            return current
        if self._command_speed_mps > 0.0:
            self._exposure = 1.0
            return current
        self._exposure *= math.exp(-dt_s / tau)
        return (current[0] * self._exposure, current[1] * self._exposure)

    def _step_autopilot(self, dt_s: float, current: tuple[float, float]) -> Kinematics:
        """A step with the second-order autopilot and/or the heading noise."""
        config, now = self.config, self._now
        if config.second_order:
            phi = self._phi.get(dt_s)
            if phi is None:
                phi = transition_matrix(
                    config.heading_time_constant_s, config.heading_overshoot_pct, dt_s
                )
                self._phi[dt_s] = phi
            self._autopilot_deg, self._rate_dps = autopilot_step(
                self._autopilot_deg,
                self._rate_dps,
                self._command_heading_deg,
                dt_s,
                phi,
                config.max_yaw_rate_dps,
            )
        else:
            slewed = kinematics_step(
                Kinematics(0.0, 0.0, self._autopilot_deg, 0.0, 0.0),
                0.0,
                self._command_heading_deg,
                dt_s,
                config,
                (0.0, 0.0),
            )
            self._autopilot_deg = slewed.heading_deg
        if self._wobble_draws is not None:
            decay = math.exp(-dt_s / config.heading_noise_time_s)
            self._wobble_deg = gauss_markov(
                self._wobble_deg, config.heading_noise_sd_deg, decay, self._wobble_draws.next()
            )
        heading = wrap_deg(self._autopilot_deg + self._wobble_deg)
        turn = signed_diff_deg(heading, now.heading_deg)
        speed = _surge(now.speed_mps, self._command_speed_mps, dt_s, config)
        mid = math.radians(now.heading_deg + 0.5 * turn)
        surge = 0.5 * (now.speed_mps + speed) * dt_s
        x = now.x_m + surge * math.sin(mid) + current[0] * dt_s
        y = now.y_m + surge * math.cos(mid) + current[1] * dt_s
        return Kinematics(x, y, heading, speed, turn / dt_s)

    @property
    def kinematics(self) -> Kinematics:
        return self._now

    @property
    def plain(self) -> bool:
        """Whether every step is :func:`kinematics_step` with the config's constant current (the
        exact slew, no heading noise, no drawn or varying current)."""
        return self._plain and not self._drifting

    def cruise_steps(self, dt_s: float) -> tuple[float, float, float, float] | None:
        """For a :attr:`plain` vehicle at its commanded speed and heading, what each step of
        ``dt_s`` adds to the position, as :func:`kinematics_step` computes and adds it: (surge
        east, current east, surge north, current north); None if the next step changes speed
        or heading (or the vehicle is not plain). Such steps leave speed and heading exactly as
        they are and the yaw rate at 0 (:meth:`cruise_to` then sets the position)."""
        if not self.plain:
            return None
        now, config = self._now, self.config
        target = min(max(self._command_speed_mps, 0.0), config.max_speed_mps)
        if now.speed_mps != target or now.heading_deg != self._command_heading_deg:
            return None
        # kinematics_step's mean heading and mean surge with no turn and no change of speed
        # (0.5 * (v + v) is v exactly), so the sums below are bit for bit its own.
        mid = math.radians(now.heading_deg)
        surge = now.speed_mps * dt_s
        return (
            surge * math.sin(mid),
            config.current_east_mps * dt_s,
            surge * math.cos(mid),
            config.current_north_mps * dt_s,
        )

    def cruise_to(self, x_m: float, y_m: float, t_s: float) -> None:
        """Put the cruising vehicle at the position its :meth:`cruise_steps` reached by ``t_s``
        (speed and heading unchanged, yaw rate 0)."""
        now = self._now
        self._now = Kinematics(x_m, y_m, now.heading_deg, now.speed_mps, 0.0)
        self._t_s = t_s
