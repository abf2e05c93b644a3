"""The VFH+ parameters of one decision-maker, in two profiles.

* ``paper``: Ulrich and Borenstein's VFH+ as the paper's section 2.2 applies it (certainty grid,
  four stages, hysteresis, turning circles). Its defaults are :class:`avoider_b2.config.B2Config`'s
  and the vehicle's numbers from HELLO (Table 1: diameter 2 m, detection range 15 m, danger
  range 5 m).
* ``matlab``: the rules of MATLAB's ``controllerVFH`` (see :mod:`avoider_b2.matlab`), for users
  who prototype there and need the same answers; build it with :meth:`VfhParams.matlab`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import TYPE_CHECKING, TypedDict

from avoider_b2.config import GridConfig, VfhConfig

if TYPE_CHECKING:
    from typing_extensions import Unpack

PROFILES = ("paper", "matlab")
_GRID = GridConfig()
_VFH = VfhConfig()


class VehicleNumbers(TypedDict, total=False):
    """The vehicle's numbers :meth:`VfhParams.paper` takes (from HELLO); any left out keep the
    field default."""

    sectors: int
    robot_radius_m: float
    safety_distance_m: float
    turning_radius_m: float


@dataclass(frozen=True)
class VfhParams:
    """Every number a VFH+ decision uses. Lengths in metres, angles in degrees unless named."""

    profile: str = "paper"
    sectors: int = 360
    robot_radius_m: float = 1.0
    safety_distance_m: float = 5.0
    turning_radius_m: float = 0.0
    tau_low: float = _VFH.tau_low
    tau_high: float = _VFH.tau_high
    mu1: float = _VFH.mu1
    mu2: float = _VFH.mu2
    mu3: float = _VFH.mu3
    cell_m: float = _GRID.cell_m
    grid_cells: int = _GRID.cells
    window_cells: int = _GRID.window_cells
    echo_increment: int = _GRID.echo_increment
    free_decrement: int = _GRID.free_decrement
    certainty_max: int = _GRID.certainty_max
    confirmed_certainty: int = _GRID.confirmed_certainty
    cone_clearing: bool = _GRID.cone_clearing
    cone_clear_tol_m: float = _GRID.cone_clear_tol_m
    magnitude_a: float = _VFH.magnitude_a
    mask_certainty: int = _VFH.mask_certainty
    s_max: int = _VFH.s_max
    distance_limits_m: tuple[float, float] = (0.05, 2.0)

    def __post_init__(self) -> None:
        if self.profile not in PROFILES:
            raise ValueError(
                f"profile: expected one of {', '.join(PROFILES)}, got {self.profile!r}"
            )
        if self.sectors < 1:
            raise ValueError(f"sectors: must be >= 1, got {self.sectors}")
        if self.profile == "paper" and 360 % self.sectors:
            raise ValueError(f"sectors: {self.sectors} does not divide 360")
        for name in ("robot_radius_m", "safety_distance_m", "turning_radius_m"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: must be a finite number >= 0, got {value}")
        if self.robot_radius_m + self.safety_distance_m <= 0.0:
            raise ValueError("robot_radius_m + safety_distance_m: must be > 0")
        if self.tau_low > self.tau_high:
            raise ValueError(f"tau_low: must be <= tau_high ({self.tau_high}), got {self.tau_low}")
        if self.window_cells % 2 == 0 or self.window_cells > self.grid_cells:
            raise ValueError(
                f"window_cells: must be odd and <= grid_cells ({self.grid_cells}), "
                f"got {self.window_cells}"
            )
        low, high = self.distance_limits_m
        if not 0.0 <= low < high:
            raise ValueError(f"distance_limits_m: expected 0 <= low < high, got {low}, {high}")

    @property
    def alpha_deg(self) -> float:
        """Sector width alpha = 360 / n (paper: "s = 360 / alpha is an integer")."""
        return 360.0 / self.sectors

    @property
    def r_rs_m(self) -> float:
        """Enlargement radius r_{r+s} = r_r + d_s (paper, section 2.2)."""
        return self.robot_radius_m + self.safety_distance_m

    @property
    def window_radius_cells(self) -> float:
        """(w_s - 1) / 2: the radius of the active disc, in cells."""
        return (self.window_cells - 1) / 2.0

    @property
    def magnitude_b(self) -> float:
        """b of m = c^2 (a - b d^2), from a - b ((w_s - 1)/2)^2 = 1 (d in cells)."""
        half = self.window_radius_cells
        return (self.magnitude_a - 1.0) / (half * half) if half > 0 else 0.0

    @classmethod
    def paper(
        cls, grid: GridConfig = _GRID, vfh: VfhConfig = _VFH, **vehicle: Unpack[VehicleNumbers]
    ) -> VfhParams:
        """The paper profile from B2's config tables and the vehicle's numbers
        (``sectors``, ``robot_radius_m``, ``safety_distance_m``, ``turning_radius_m``)."""
        return cls(
            profile="paper",
            tau_low=vfh.tau_low,
            tau_high=vfh.tau_high,
            mu1=vfh.mu1,
            mu2=vfh.mu2,
            mu3=vfh.mu3,
            cell_m=grid.cell_m,
            grid_cells=grid.cells,
            window_cells=grid.window_cells,
            echo_increment=grid.echo_increment,
            free_decrement=grid.free_decrement,
            certainty_max=grid.certainty_max,
            confirmed_certainty=grid.confirmed_certainty,
            cone_clearing=grid.cone_clearing,
            cone_clear_tol_m=grid.cone_clear_tol_m,
            magnitude_a=vfh.magnitude_a,
            mask_certainty=vfh.mask_certainty,
            s_max=vfh.s_max,
            **vehicle,
        )

    @classmethod
    def matlab(
        cls,
        num_angular_sectors: int = 180,
        distance_limits: tuple[float, float] = (0.05, 2.0),
        robot_radius: float = 0.1,
        safety_distance: float = 0.1,
        min_turning_radius: float = 0.1,
        histogram_thresholds: tuple[float, float] = (3.0, 10.0),
        target_direction_weight: float = 5.0,
        current_direction_weight: float = 2.0,
        previous_direction_weight: float = 2.0,
    ) -> VfhParams:
        """The MATLAB ``controllerVFH`` profile. Arguments are that object's properties in
        snake case, in its units (metres), with its defaults."""
        low, high = histogram_thresholds
        return cls(
            profile="matlab",
            sectors=int(num_angular_sectors),
            robot_radius_m=float(robot_radius),
            safety_distance_m=float(safety_distance),
            turning_radius_m=float(min_turning_radius),
            tau_low=float(low),
            tau_high=float(high),
            mu1=float(target_direction_weight),
            mu2=float(current_direction_weight),
            mu3=float(previous_direction_weight),
            distance_limits_m=(float(distance_limits[0]), float(distance_limits[1])),
        )

    def as_dict(self) -> dict[str, float]:
        """The numbers as a flat name -> float map (WELCOME's ``params``), derived ones included."""
        out: dict[str, float] = {}
        for key, value in asdict(self).items():
            if key in ("profile", "distance_limits_m"):
                continue
            out[key] = float(value)
        out["alpha_deg"] = self.alpha_deg
        out["r_rs_m"] = self.r_rs_m
        out["window_radius_m"] = self.window_radius_cells * self.cell_m
        out["magnitude_b"] = self.magnitude_b
        return out
