"""B2's configuration: one frozen dataclass, loaded from TOML with :mod:`protocol.tomlconf`.

Only the standard library and :mod:`protocol` are imported here, so a bad config is reported (and
the process exits 2) before numba is even imported.

Example ``b2.toml`` (every key optional; the values shown are the defaults)::

    bind = "tcp://127.0.0.1:5555"
    log_level = "info"
    max_sessions = 64
    session_idle_s = 300.0

    [security]
    mode = "curve"                                 # or "plaintext", loopback bind only
    secret_key = "/etc/auh/keys/b2.key_secret"
    authorized_dir = "/etc/auh/keys/authorized"    # allowed B1 public keys, *.key

    [grid]
    cell_m = 0.5
    cells = 128
    window_cells = 61
    echo_increment = 3
    free_decrement = 1
    certainty_max = 15
    confirmed_certainty = 6

    [vfh]
    magnitude_a = 10.0
    tau_low = 100.0
    tau_high = 200.0
    mask_certainty = 6
    s_max = 16
    mu1 = 5.0
    mu2 = 2.0
    mu3 = 2.0

The vehicle's own numbers (radius r_r, safety distance d_s, sonar range, sector count, yaw rate)
are not configured here: B1 sends them in HELLO, so both boards always agree on them.

How the grid and threshold defaults fit together (cells of 0.5 m, window radius
(w_s - 1)/2 = 30 cells = 15 m, magnitude m = c^2 (a - b d^2) with a = 10, so b = (a - 1)/30^2 =
0.01 per cell^2; m falls from 10 c^2 at the vehicle through 9 c^2 at the 5 m danger range to
c^2 at the window edge):

* one echo (c = 3) gives m <= 9 * 10 = 90 < tau_low anywhere in the window: a single stray echo
  never blocks a sector on its own, and at the window edge (m = 9) it is far below both
  thresholds;
* two echoes in a cell (c = 6) give m = 36 * 9 = 324 > tau_high at the 5 m danger range, and
  block out to 10.5 m; three echoes (c = 9) block out to 13.7 m; a saturated cell (c = 15,
  m >= 225) blocks anywhere in the window;
* a sector needs H > tau_high = 200 to become blocked and H < tau_low = 100 to become free again;
  in between it keeps its previous state (stage 2 hysteresis), so a blocked sector is not
  released by one fading cell.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, replace
from pathlib import Path

from protocol.security import MODES, plaintext_problem
from protocol.tomlconf import ConfigError, build, field, read_toml
from protocol.transport import DEFAULT_ENDPOINT

LOG_LEVELS = ("debug", "info", "warning", "error")


@dataclass(frozen=True)
class GridConfig:
    """The certainty grid (VFH+ stage 1's input) and its active window."""

    cell_m: float = field(
        0.5,
        min=0.05,
        max=5.0,
        doc="Cell edge in metres. 0.5 m: a quarter of the AUH's 2 m diameter (Table 1), fine "
        "enough that a 1 deg sweep at the 5 m danger range puts about six beams into each cell "
        "of an obstacle's face, coarse enough that a 15 m window is only 61 x 61 cells.",
    )
    cells: int = field(
        128,
        min=16,
        max=4096,
        doc="Cells along each side of the rolling, vehicle-centred grid. 128 x 0.5 m = 64 m: "
        "the grid remembers 32 m around the vehicle in every direction, twice the 15 m "
        "detection range (Table 1), so an obstacle seen ahead stays in memory until the "
        "vehicle is well past it (the paper's steps 5-13), and memory stays 16 KiB per session "
        "whatever the survey area.",
    )
    window_cells: int = field(
        61,
        min=3,
        max=4095,
        doc="w_s: side of the active window in cells (odd). 61 cells of 0.5 m: a radius of "
        "(w_s - 1)/2 = 30 cells = 15 m, the detection range (Table 1), so everything the sonar "
        "can see takes part in the decision. Only the disc of that radius is active (see "
        "avoider_b2.vfh.kernels.gather_active).",
    )
    echo_increment: int = field(
        3,
        min=1,
        max=255,
        doc="Certainty added to the cell of an echo. 3, as in Borenstein and Koren's HIMM: a "
        "few pings confirm an obstacle (two echoes already block at the danger range).",
    )
    free_decrement: int = field(
        1,
        min=0,
        max=255,
        doc="Certainty taken from each cell a beam crosses before its echo, and from every cell "
        "along a no-echo beam. 1, as in HIMM: an echo needs three empty beams through it to be "
        "forgotten, so noise fades within one sweep while a real obstacle keeps its echoes.",
    )
    certainty_max: int = field(
        15,
        min=1,
        max=255,
        doc="Cap of a cell's certainty value c. 15, as in VFH and VFH+.",
    )
    confirmed_certainty: int = field(
        6,
        min=0,
        max=255,
        doc="A cell at or above this certainty is confirmed: free beams no longer lower it "
        "below this level (0: HIMM's plain rule, everything fades). 6, two echoes' worth: the "
        "seafloor does not move, and grazing beams must not erase the tip of a corner, while "
        "a single spurious echo (3) still fades within a sweep.",
    )
    cone_clearing: bool = field(
        True,
        doc="Under a beam of non-zero width (B1's HELLO), every cell lying wholly inside the "
        "beam's cone nearer than its echo less cone_clear_tol_m goes down by free_decrement, "
        "once per ping, not only the cells on its axis: the sounder answers with the nearest "
        "return anywhere in its cone, so the sector before the echo is water (Moravec and "
        "Elfes' sonar model). A cell the cone's edge cuts may hold an obstacle beside the cone "
        "and is left alone. False: the axis only. A thin beam (width 0, the paper's) is one ray "
        "either way.",
    )
    cone_clear_tol_m: float = field(
        0.5,
        min=0.0,
        max=5.0,
        doc="How far short of the echo the cone's clearing stops, in metres. 0.5 m, one cell: "
        "the cells a ray crosses just before the range hold parts as far as the echo, and the "
        "range itself is noisy (0.05 m in the realistic profile).",
    )

    def __post_init__(self) -> None:
        if self.confirmed_certainty > self.certainty_max:
            raise ValueError(
                f"confirmed_certainty: must be <= certainty_max ({self.certainty_max}), "
                f"got {self.confirmed_certainty}"
            )
        if self.window_cells % 2 == 0:
            raise ValueError(f"window_cells: must be odd, got {self.window_cells}")
        if self.window_cells > self.cells:
            raise ValueError(
                f"window_cells: must be <= cells ({self.cells}), got {self.window_cells}"
            )


@dataclass(frozen=True)
class VfhConfig:
    """VFH+ stages 2-4 (Ulrich and Borenstein 1998; the paper's section 2.2)."""

    magnitude_a: float = field(
        10.0,
        min=1.0,
        max=1.0e6,
        doc="a in m = c^2 (a - b d^2), d in cells; b follows from a - b ((w_s - 1)/2)^2 = 1. "
        "10: a cell next to the vehicle weighs ten times a cell at the window edge, and a cell "
        "at the 5 m danger range nine times (see the module docstring for what that means "
        "with the thresholds).",
    )
    tau_low: float = field(
        100.0,
        min=0.0,
        doc="Stage 2: a sector with H below this is free. 100 > 90, the largest magnitude of "
        "one echo anywhere in the window.",
    )
    tau_high: float = field(
        200.0,
        min=0.0,
        doc="Stage 2: a sector with H above this is blocked. 200 < 324, the magnitude of a cell "
        "confirmed by two echoes at the 5 m danger range.",
    )
    mask_certainty: int = field(
        6,
        min=1,
        max=255,
        doc="Stage 3: only cells with c >= this can close a turning circle (VFH+'s c > tau). "
        "6 = two echoes at the default increment, the same evidence that blocks a sector.",
    )
    s_max: int = field(
        16,
        min=1,
        max=3600,
        doc="Stage 4: an opening of s_max sectors or more is wide. 16, Ulrich and Borenstein's "
        "value; with 1 deg sectors a wide opening's candidates lie 8 deg inside its borders.",
    )
    mu1: float = field(5.0, min=0.0, doc="Stage 4 weight of the target direction (paper: 5).")
    mu2: float = field(2.0, min=0.0, doc="Stage 4 weight of the current heading (paper: 2).")
    mu3: float = field(2.0, min=0.0, doc="Stage 4 weight of the previous direction (paper: 2).")

    def __post_init__(self) -> None:
        if self.tau_low > self.tau_high:
            raise ValueError(
                f"tau_low: must be <= tau_high ({self.tau_high:g}), got {self.tau_low:g}"
            )


@dataclass(frozen=True)
class B2SecurityConfig:
    """The link's security (see protocol.security and the deploy notes on keys)."""

    mode: str = field(
        "curve",
        choices=MODES,
        doc='"curve": CURVE encryption, and only the allowed B1 keys get a reply (the default, '
        'so that forgetting this table never opens the link). "plaintext": no encryption, no '
        "authentication; allowed only with a loopback bind (software-in-the-loop on one host).",
    )
    secret_key: str = field(
        "/etc/auh/keys/b2.key_secret",
        doc="B2's own certificate with its secret key (auh-deploy keys), mode 0600. Under "
        "systemd the unit passes it with LoadCredential= under the same file name.",
    )
    authorized_dir: str = field(
        "/etc/auh/keys/authorized",
        doc="Directory of the allowed B1 public keys (*.key); every other client is refused.",
    )


@dataclass(frozen=True)
class B2Config:
    """Everything ``auh-b2`` reads from its config file; missing keys take these defaults."""

    bind: str = field(
        DEFAULT_ENDPOINT,
        doc="The ROUTER's endpoint, tcp://HOST:PORT (port 0 = any free port). Loopback by "
        "default; the deployed B2 binds the inter-board link's address.",
    )
    log_level: str = field("info", choices=LOG_LEVELS, doc="stderr log level.")
    max_sessions: int = field(
        64,
        min=1,
        max=4096,
        doc="Most B1 sessions kept at once; a new HELLO beyond this evicts the longest idle. "
        "One B1 is the real system; 64 leaves room for benchmarks and restarts at 16 KiB each.",
    )
    session_idle_s: float = field(
        300.0,
        min=0.0,
        min_exclusive=True,
        doc="A session that sends nothing for this long is dropped (its B1 gets no_session and "
        "says HELLO again). 5 min: far longer than any hover-and-sweep pause.",
    )
    grid: GridConfig = field(GridConfig())
    vfh: VfhConfig = field(VfhConfig())
    security: B2SecurityConfig = field(B2SecurityConfig())

    def __post_init__(self) -> None:
        problem = endpoint_problem(self.bind)
        if problem:
            raise ValueError(f"bind: {problem}")
        if self.security.mode == "plaintext" and plaintext_problem(self.bind, "bind"):
            raise ValueError(f"security.mode: {plaintext_problem(self.bind, 'bind')}")


def endpoint_problem(endpoint: str) -> str:
    """Why ``endpoint`` cannot be bound ("" when it looks bindable)."""
    if endpoint.startswith(("ipc://", "inproc://")) and len(endpoint.split("://", 1)[1]) > 0:
        return ""
    if not endpoint.startswith("tcp://"):
        return f"expected tcp://HOST:PORT, got {endpoint!r}"
    host, sep, port = endpoint[len("tcp://") :].rpartition(":")
    if not sep or not host:
        return f"expected tcp://HOST:PORT, got {endpoint!r}"
    if port != "*" and not (port.isdigit() and 0 <= int(port) <= 65535):
        return f"expected a port in 0-65535, got {port!r}"
    return ""


def load_config(path: str | Path | None) -> B2Config:
    """The config in ``path`` (TOML), or the defaults when ``path`` is None.

    Raises :class:`protocol.tomlconf.ConfigError` naming the file and the key at fault.
    """
    if path is None:
        return B2Config()
    return build(B2Config, read_toml(path), str(path))


def with_overrides(config: B2Config, args: argparse.Namespace) -> B2Config:
    """``config`` with the command line's ``--bind``, ``--log-level`` and ``--plaintext``
    applied (ConfigError when the result is not allowed, e.g. plaintext off loopback)."""
    bind = args.bind if args.bind is not None else config.bind
    problem = endpoint_problem(bind)
    if problem:
        raise ConfigError(f"--bind: {problem}")
    level = args.log_level if args.log_level is not None else config.log_level
    security = config.security
    if getattr(args, "plaintext", False):
        security = replace(security, mode="plaintext")
    try:
        return replace(config, bind=bind, log_level=level, security=security)
    except ValueError as exc:
        raise ConfigError(f"command line: {exc}") from None
