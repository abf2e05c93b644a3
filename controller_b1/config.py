"""B1's configuration: one frozen dataclass, loaded from TOML, every key checked.

Defaults come from the paper's Table 1 where it gives one (diameter 2 m, 0.8 m/s, angle step
1 deg, detection range 15 m, danger range 5 m, detection number 15); every other default says why
it is what it is. Command-line options override the file.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from controller_b1.failsafe import FailsafeConfig
from controller_b1.mission import MissionConfig
from controller_b1.pilot import MotionConfig
from controller_b1.revisit import RevisitConfig
from controller_b1.sweep import SweepConfig
from protocol.security import MODES, plaintext_problem
from protocol.tomlconf import ConfigError, build, field, read_toml
from protocol.transport import DEFAULT_ENDPOINT


@dataclass(frozen=True)
class VehicleConfig:
    radius_m: float = field(1.0, min=0.01, min_exclusive=True)
    """Table 1: diameter 2 m. Used only when the backend does not report its own radius."""
    safety_distance_m: float = field(2.0, min=0.0, max=50.0)
    """d_s of VFH+ (r_rs = r_r + d_s): the clearance B2 keeps from every obstacle cell. Our
    choice: 2 m, so that a 5 m danger range leaves 2 m between the enlarged obstacle and the
    vehicle when avoidance starts, and gaps narrower than 2 (1 + 2) = 6 m are refused."""
    sectors: int = field(360, min=4, max=3600)
    """VFH+ sectors: alpha = 1 deg, matching the 1 deg angle step of Table 1."""


@dataclass(frozen=True)
class SecurityConfig:
    mode: str = field("curve", choices=MODES)
    """"curve" (the default, so that a config without this table never opens the link): the
    link is encrypted, B1 proves itself with its key pair and talks only to the holder of B2's
    secret key. "plaintext": no encryption or authentication; loopback `connect` only (SIL)."""
    secret_key: str = "/etc/auh/keys/b1.key_secret"
    """B1's own certificate with its secret key (auh-deploy keys), mode 0600. Under systemd the
    unit passes it with LoadCredential= under the same file name."""
    server_key: str = "/etc/auh/keys/b2.key"
    """B2's public key, pinned: a server without the matching secret key gets no handshake."""
    handshake_hellos: int = field(5, min=1, max=1000)
    """Unanswered HELLOs (one per failsafe.hello_period_s) after which B1 logs that the CURVE
    handshake is not completing. 5 s at the default period: a reachable B2 answers within one
    period once it is READY."""


@dataclass(frozen=True)
class B1Config:
    connect: str = DEFAULT_ENDPOINT
    """B2's endpoint (its ROUTER)."""
    backend: str = "sim"
    """Vehicle and sonar drivers: "sim", or "module:factory" for the vehicle's own drivers."""
    scenario: str = "paper-case2"
    """For the sim backend: a built-in scenario name or a scenario TOML file."""
    seed: int = field(-1, min=-1)
    """For the sim backend: the RNG seed; -1 takes the scenario's own."""
    realtime: bool = False
    """Pace the loop by the wall clock. Off in SIL: lockstep with B2's replies, as fast as they
    come. Hardware backends are paced by their own drivers."""
    control_period_s: float = field(0.1, min=0.005, max=1.0)
    """The fixed control step (10 Hz, the ping rate of a typical 15 m single-beam sounder)."""
    telemetry_dir: str = ""
    """Where trajectory.csv, decisions.csv, histograms.jsonl and mission.json go ("" = none)."""
    state_dir: str = ""
    """Where mission progress is persisted ("" = not persisted)."""
    histogram_decisions: int = field(3, min=0, max=1000)
    """Ask B2 for the stage histograms on this many first decisions of each avoidance."""
    progress_period_s: float = field(30.0, min=0.1)
    """Log the status line (``progress waypoint=N/TOTAL ...``, which auh-sil draws its bar
    from) at least this often (simulated/backend time)."""
    vehicle: VehicleConfig = field(VehicleConfig())
    motion: MotionConfig = field(MotionConfig())
    sweep: SweepConfig = field(SweepConfig())
    mission: MissionConfig = field(MissionConfig())
    revisit: RevisitConfig = field(RevisitConfig())
    failsafe: FailsafeConfig = field(FailsafeConfig())
    security: SecurityConfig = field(SecurityConfig())

    @property
    def lockstep(self) -> bool:
        """SIL in lockstep: the sim backend, not paced by the wall clock. The simulation waits for
        B2 there (the session before the first step, each DECIDE's answer), and the DECIDE
        deadline runs on the simulated clock (``failsafe.FailsafeConfig``)."""
        return self.backend == "sim" and not self.realtime

    def __post_init__(self) -> None:
        if self.sweep.danger_range_m >= self.sweep.detection_range_m:
            raise ValueError(
                "sweep.danger_range_m: must be below sweep.detection_range_m "
                f"({self.sweep.danger_range_m} >= {self.sweep.detection_range_m})"
            )
        if not self.connect.startswith(("tcp://", "ipc://", "inproc://")):
            raise ValueError(f"connect: expected tcp://HOST:PORT, got {self.connect!r}")
        if self.security.mode == "plaintext" and plaintext_problem(self.connect, "connect"):
            raise ValueError(f"security.mode: {plaintext_problem(self.connect, 'connect')}")


def load_config(path: str | Path | None) -> B1Config:
    """The config from ``path``, or the defaults when there is none. Raises ConfigError."""
    if path is None:
        return B1Config()
    return build(B1Config, read_toml(path), str(path))


__all__ = ["B1Config", "ConfigError", "SecurityConfig", "VehicleConfig", "load_config"]
