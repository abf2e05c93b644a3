"""One B1's avoider session, without sockets: its grid, its VFH+ memory and the decisions.

:class:`Avoider` is what the service keeps per client and what benchmarks time: it takes decoded
protocol messages (``fuse(Ranges)``, ``decide(Decide) -> Heading``) and owns nothing but arrays,
so the whole service path minus the network is ``decode -> fuse/decide -> encode``.
"""

from __future__ import annotations

import array
import math
import time

import numpy as np

from avoider_b2.config import B2Config
from avoider_b2.fence import Fence
from avoider_b2.grid import CertaintyGrid
from avoider_b2.params import VfhParams
from avoider_b2.vfh.kernels import (
    candidate_directions,
    clear_to_target,
    decide_kernel,
    select_direction,
)
from avoider_b2.vfh.pipeline import Workspace
from controller_b1.geo import bearing_deg
from protocol.messages import Decide, Heading, Hello, Ranges


class Refused(ValueError):
    """A HELLO this B2 will not work with; the message says why (ERROR code "refused")."""


def target_deg(decide: Decide) -> float:
    """The target direction of stage 4: the bearing from the DECIDE pose to its target, degrees
    clockwise from north in [0, 360), or the vehicle's heading when the two points coincide
    (there is no direction to go)."""
    dx, dy = decide.target_x_m - decide.x_m, decide.target_y_m - decide.y_m
    bearing = bearing_deg(decide.x_m, decide.y_m, decide.target_x_m, decide.target_y_m)
    if (dx == 0.0 and dy == 0.0) or math.isnan(bearing):
        return float(decide.heading_deg)
    # bearing_deg keeps the sign of a zero: due north with dx = -0.0 it says -0.0. Adding 0.0
    # makes that +0.0, so the candidate and the HEADING built from it never carry a signed zero.
    return bearing + 0.0


def turning_radius_m(speed_mps: float, max_yaw_rate_dps: float) -> float:
    """The tightest turn at ``speed_mps``: r = v / omega_max (omega in rad/s); 0 when hovering,
    which is what lets stage 3 mask nothing while the AUH turns on the spot."""
    if speed_mps <= 0.0:
        return 0.0
    return speed_mps / math.radians(max_yaw_rate_dps)


class Avoider:
    """The certainty grid and VFH+ state of one B1 (one HELLO).

    ``fuse`` feeds a RANGES into the grid; ``decide`` runs stages 1-4 on the active window
    centred on the DECIDE pose and returns the HEADING. The hysteresis memory (last H^B) and the
    previous direction carry from one decision to the next; a new session starts all free with
    no previous direction.
    """

    def __init__(
        self,
        params: VfhParams,
        *,
        max_yaw_rate_dps: float,
        sonar_max_range_m: float,
        beam_width_deg: float = 0.0,
    ) -> None:
        if params.profile != "paper":
            raise ValueError("Avoider runs the paper profile; use avoider_b2.steer for MATLAB's")
        if not (math.isfinite(max_yaw_rate_dps) and max_yaw_rate_dps > 0.0):
            raise ValueError(f"max_yaw_rate_dps: must be > 0, got {max_yaw_rate_dps}")
        self.params = params
        self.max_yaw_rate_dps = float(max_yaw_rate_dps)
        self.sonar_max_range_m = float(sonar_max_range_m)
        self.grid = CertaintyGrid(
            cell_m=params.cell_m,
            cells=params.grid_cells,
            echo_increment=params.echo_increment,
            free_decrement=params.free_decrement,
            certainty_max=params.certainty_max,
            confirmed_certainty=params.confirmed_certainty,
            beam_width_deg=beam_width_deg,
            cone_clear_tol_m=params.cone_clear_tol_m if params.cone_clearing else None,
        )
        self.work = Workspace(params.window_cells, params.sectors)
        self.fence: Fence | None = None
        """The geofence from HELLO (protocol v2): its no-go zones are laid over the grid at each
        decision, and the directions that lead out of the fence are blocked in H^M."""
        self.previous_deg = math.nan
        self.decisions = 0
        self.last_target_deg = math.nan
        # decide_kernel's constant arguments, in its order, as the exact types it was
        # compiled for (a Python int where it takes a float would compile a second version).
        # r_rs in cells comes between the two: a DECIDE may set its own (protocol v4).
        self._window_and_magnitude = (
            float(params.window_radius_cells),
            float(params.magnitude_a),
            float(params.magnitude_b),
        )
        self._thresholds = (float(params.tau_low), float(params.tau_high))
        self._masking = (
            float(params.mask_certainty),
            int(params.s_max),
            float(params.mu1),
            float(params.mu2),
            float(params.mu3),
        )

    @classmethod
    def from_hello(cls, hello: Hello, config: B2Config | None = None) -> Avoider:
        """A fresh session for ``hello`` with ``config``'s grid and VFH+ tables.

        Raises :class:`Refused` for a HELLO no VFH+ can serve (sectors that do not divide 360).
        """
        config = config if config is not None else B2Config()
        if 360 % hello.sectors:
            raise Refused(
                f"HELLO.sectors: {hello.sectors} does not divide 360 "
                "(VFH+ needs whole sectors of 360/n degrees)"
            )
        params = VfhParams.paper(
            config.grid,
            config.vfh,
            sectors=hello.sectors,
            robot_radius_m=hello.vehicle_radius_m,
            safety_distance_m=hello.safety_distance_m,
        )
        avoider = cls(
            params,
            max_yaw_rate_dps=hello.max_yaw_rate_dps,
            sonar_max_range_m=hello.sonar_max_range_m,
            beam_width_deg=hello.beam_width_deg,
        )
        if hello.fence_m is not None and hello.fence_margin_m is not None:
            try:
                avoider.fence = Fence.from_wire(hello.fence_m, hello.fence_margin_m, params.cell_m)
            except ValueError as exc:
                raise Refused(f"HELLO.fence_m: {exc}") from None
        return avoider

    def welcome_params(self) -> dict[str, float]:
        """The VFH+ parameters this session uses (WELCOME's ``params``)."""
        out = self.params.as_dict()
        del out["turning_radius_m"]
        out["max_yaw_rate_dps"] = self.max_yaw_rate_dps
        out["sonar_max_range_m"] = self.sonar_max_range_m
        out["beam_width_deg"] = self.grid.beam_width_deg
        return out

    def fuse(self, ranges: Ranges) -> int:
        """Fuse one RANGES into the grid; returns how many echoes landed in it."""
        fan = None
        if ranges.bearing_start_deg is not None:
            fan = (ranges.bearing_start_deg, ranges.bearing_step_deg or 0.0)
        return self.grid.fuse(
            ranges.x_m, ranges.y_m, ranges.bearings_deg, ranges.ranges_m, ranges.max_range_m, fan
        )

    def decide(self, decide: Decide, *, seq: int = 0, stamp_ns: int = 0) -> Heading:
        """Stages 1-4 at the DECIDE pose: the HEADING answering ``decide.seq``.

        Mode ``free`` when the chosen direction is the target bearing itself, ``avoiding`` when
        VFH+ picked another candidate, ``blocked`` (no heading) when there is none.
        ``compute_us`` is the time of the compiled stages 1-4. A DECIDE that sets
        ``safety_distance_m`` (v4) is decided with r_rs = r_r + that value; raises
        :class:`Refused` when it is above the session's d_s.
        """
        p = self.params
        r_rs_m = self.decision_r_rs_m(decide)
        heading = float(decide.heading_deg)
        target = target_deg(decide)
        turn_cells = turning_radius_m(decide.speed_mps, self.max_yaw_rate_dps) / p.cell_m
        self.grid.recentre(decide.x_m, decide.y_m)
        i0, j0, px, py = self.grid.window_origin(decide.x_m, decide.y_m, p.window_cells)
        w = self.work
        start_ns = time.perf_counter_ns()
        certainty = self.grid.certainty
        reach_m = math.hypot(decide.target_x_m - decide.x_m, decide.target_y_m - decide.y_m)
        if self.fence is not None:
            certainty = self.fence.overlay(
                certainty,
                i0,
                j0,
                p.window_cells,
                p.certainty_max,
                (decide.x_m, decide.y_m),
                reach_m + p.r_rs_m,
            )
        radius_cells, magnitude_a, magnitude_b = self._window_and_magnitude
        tau_low, tau_high = self._thresholds
        best, count, active, right, left = decide_kernel(
            certainty,
            i0,
            j0,
            p.window_cells,
            px,
            py,
            radius_cells,
            magnitude_a,
            magnitude_b,
            float(r_rs_m / p.cell_m),
            tau_low,
            tau_high,
            heading,
            target,
            self.previous_deg,
            turn_cells,
            turn_cells,
            *self._masking,
            w.dx,
            w.dy,
            w.certainty,
            w.scratch,
            w.primary,
            w.binary,
            w.binary,
            w.masked,
            w.candidates,
            w.is_target,
        )
        fence_blocked = None
        if self.fence is not None:
            best, count, fence_blocked = self._within_fence(
                decide, reach_m, r_rs_m, heading, target, best, count
            )
        chosen = math.nan if best < 0 else float(w.candidates[best])
        if chosen != target and self._target_in_reach(
            decide, reach_m, r_rs_m, target, active, fence_blocked
        ):
            chosen = target
        compute_us = (time.perf_counter_ns() - start_ns) / 1000.0
        w.active, w.candidate_count, w.right_deg, w.left_deg = active, count, right, left
        self.decisions += 1
        self.last_target_deg = target
        if math.isnan(chosen):
            self.previous_deg = math.nan
            heading_deg, mode = None, "blocked"
        else:
            self.previous_deg = chosen
            heading_deg = chosen
            mode = "free" if abs((chosen - target + 180.0) % 360.0 - 180.0) <= 1e-9 else "avoiding"
        primary = binary = masked = None
        if decide.histograms:
            primary = array.array("f")
            primary.frombytes(self.work.primary.astype(np.float32).tobytes())
            binary = self.work.binary.tobytes()
            masked = self.work.masked.tobytes()
        return Heading(
            seq=seq,
            stamp_ns=stamp_ns,
            answers=decide.seq,
            heading_deg=heading_deg,
            mode=mode,
            compute_us=compute_us,
            primary=primary,
            binary=binary,
            masked=masked,
        )

    def decision_r_rs_m(self, decide: Decide) -> float:
        """r_rs for this decision: the session's, or r_r plus the DECIDE's own
        ``safety_distance_m`` (v4), which may only lower d_s. Raises :class:`Refused` above it."""
        p = self.params
        wanted = decide.safety_distance_m
        if wanted is None:
            return p.r_rs_m
        if wanted > p.safety_distance_m:
            raise Refused(
                f"DECIDE.safety_distance_m: {wanted:g} m is more than this session's "
                f"{p.safety_distance_m:g} m (HELLO.safety_distance_m); a DECIDE may only lower it"
            )
        return p.robot_radius_m + wanted

    def _target_in_reach(
        self,
        decide: Decide,
        reach_m: float,
        r_rs_m: float,
        target: float,
        active: int,
        fence_blocked: np.ndarray | None,
    ) -> bool:
        """Whether the target itself may be flown to although H^M blocks its direction: the
        straight line to it passes r_rs clear of every occupied cell of the window, and it
        leads out of no fence.

        VFH+ blocks a direction for an enlarged cell anywhere along it, however far beyond the
        target: a revisit pass point 3.8 m from a rock (r_rs = 3 m) was refused from 2.7 m
        away, because the rock's enlargement covered the direction beyond the point, and the
        vehicle circled it until its time ran out. The target is where B1 stops or turns (a
        waypoint, the look-ahead point on a lane), so cells beyond it do not matter; cells
        beside the line do, and every occupied cell counts, however weak, so this never goes
        where VFH+ would not keep r_rs. ``reach_m``: the target's distance; ``r_rs_m``: this
        decision's r_rs."""
        p, w = self.params, self.work
        if reach_m <= 0.0 or reach_m + r_rs_m > p.window_radius_cells * p.cell_m:
            return False
        sector = round(target / (360.0 / p.sectors)) % p.sectors
        if not w.masked[sector]:
            return False  # stage 4 passed over an open target: its choice stands
        if fence_blocked is not None and fence_blocked[sector]:
            return False
        return bool(
            clear_to_target(
                w.dx,
                w.dy,
                active,
                (decide.target_x_m - decide.x_m) / p.cell_m,
                (decide.target_y_m - decide.y_m) / p.cell_m,
                r_rs_m / p.cell_m,
            )
        )

    def _within_fence(
        self,
        decide: Decide,
        reach_m: float,
        r_rs_m: float,
        heading: float,
        target: float,
        best: int,
        count: int,
    ) -> tuple[int, int, np.ndarray | None]:
        """Stage 3's H^M with the directions that lead out of the fence blocked, and stage 4
        again on it: (chosen index or -1, candidate count, the fence's blocked sectors or None).
        Unchanged when none leads out.

        The lookahead is r_rs, or the target's distance when that is shorter: the centre stops
        at its target, so a lane end on the area's edge is not refused for the fence beyond."""
        assert self.fence is not None
        p, w = self.params, self.work
        lookahead_m = max(p.cell_m, min(r_rs_m, reach_m))
        outward = self.fence.outward(decide.x_m, decide.y_m, lookahead_m, p.sectors)
        if outward is None:
            return best, count, None
        np.maximum(w.masked, outward, out=w.masked)
        _, s_max, mu1, mu2, mu3 = self._masking
        count = candidate_directions(w.masked, target, s_max, w.candidates, w.is_target)
        best = select_direction(
            w.candidates, count, target, heading, self.previous_deg, mu1, mu2, mu3
        )
        return best, count, outward

    def candidates_deg(self) -> list[float]:
        """The last decision's stage 4 candidates, in the order stage 4 listed them."""
        return self.work.candidates[: self.work.candidate_count].tolist()
