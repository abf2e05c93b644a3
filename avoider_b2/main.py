"""``auh-b2``: the B2 avoider process (``python -m avoider_b2`` is the same).

``auh-b2 [--config b2.toml] [--bind tcp://HOST:PORT] [--log-level LEVEL] [--plaintext]``

* A config error (unknown key, value out of range, plaintext on a non-loopback bind) or a key
  file that cannot be used (missing, secret key readable by others) prints the message naming
  the key or file and exits 2 before anything is bound.
* Then it warms up every numba kernel, binds and serves (:mod:`avoider_b2.service`) until
  SIGTERM or SIGINT: close the socket, exit 0. A stop signal during the warm-up exits 0 at once.
* A warm-up that fails or a bind that fails exits 1.
* ``--check`` stops after the config and the key files: exit 0 (or 2, as above), nothing bound.

Logs go to stderr, one line each, starting with ``auh-b2``.
"""

from __future__ import annotations

import argparse
import logging
import os
import signal
import sys
from types import FrameType

from avoider_b2.config import LOG_LEVELS, load_config, with_overrides
from avoider_b2.service import LOG, Stop, serve, warm_up
from protocol.messages import PROTOCOL_VERSION, SUPPORTED_VERSIONS
from protocol.security import KeyFileError, server_curve
from protocol.tomlconf import ConfigError
from protocol.version import add_version_argument

EXIT_OK = 0
EXIT_FAILED = 1
EXIT_USAGE = 2
"""``auh-b2``'s exit codes: 0 stopped (or ``--check`` passed), 1 a failed warm-up or bind, 2 a bad
config or key file (before anything binds)."""


def _configure_logging(level: str) -> None:
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("auh-b2 %(levelname)s %(message)s"))
    LOG.handlers[:] = [handler]
    LOG.setLevel(level.upper())
    LOG.propagate = False


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="auh-b2",
        description=(
            "B2 avoider: certainty grid and VFH+ behind a ZeroMQ ROUTER (protocol "
            f"v{PROTOCOL_VERSION}; decodes {', '.join(f'v{v}' for v in SUPPORTED_VERSIONS)})."
        ),
    )
    add_version_argument(parser)
    parser.add_argument(
        "--check",
        action="store_true",
        help="validate the config and key files and exit 0 or 2; binds nothing",
    )
    parser.add_argument("--config", metavar="FILE", help="TOML config (default: built-in defaults)")
    parser.add_argument(
        "--bind", metavar="ENDPOINT", help="tcp://HOST:PORT to bind, overriding the config's bind"
    )
    parser.add_argument("--log-level", choices=LOG_LEVELS, help="stderr log level (default: info)")
    parser.add_argument(
        "--plaintext",
        action="store_true",
        help="no CURVE: plaintext link, allowed only on a loopback bind (software-in-the-loop)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``auh-b2`` and ``python -m avoider_b2``."""
    args = _parser().parse_args(argv)
    try:
        config = with_overrides(load_config(args.config), args)
    except ConfigError as exc:
        print(f"auh-b2 ERROR config: {exc}", file=sys.stderr)
        return EXIT_USAGE
    curve = None
    if config.security.mode == "curve":
        try:
            curve = server_curve(config.security.secret_key, config.security.authorized_dir)
        except KeyFileError as exc:
            print(f"auh-b2 ERROR keys: {exc}", file=sys.stderr)
            return EXIT_USAGE
    if args.check:
        allowed = "" if curve is None else f", {len(curve.allowed)} allowed client key(s)"
        print(f"auh-b2 check {args.config or '(defaults)'}: OK")
        print(f"  bind {config.bind}, security {config.security.mode}{allowed}")
        return EXIT_OK
    _configure_logging(config.log_level)
    # Until the loop runs there is nothing to close: a stop signal during a (cold, possibly
    # long) compilation ends the process at once.
    signal.signal(signal.SIGTERM, _exit_now)
    signal.signal(signal.SIGINT, _exit_now)
    import numba

    cache_dir = os.environ.get("NUMBA_CACHE_DIR") or "next to the package sources"
    LOG.info("starting: numba %s, kernel cache %s", numba.__version__, cache_dir)
    try:
        seconds = warm_up(config)
    except Exception as exc:
        LOG.error("warm-up failed: %s: %s", type(exc).__name__, exc)
        return EXIT_FAILED
    LOG.info("warm-up done in %.2fs", seconds)
    stop = Stop()
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    status = serve(config, stop, curve=curve)
    if stop.requested:
        # The socket and context are closed; what is left is the interpreter tearing down
        # numba and LLVM, which takes a few tenths of a second here and longer on a Jetson at
        # low clocks. Nothing in it matters any more, so end now and keep SIGTERM -> exit fast.
        logging.shutdown()
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    return status


def _exit_now(signum: int, frame: FrameType | None) -> None:
    LOG.info("stopped on %s during start-up", signal.Signals(signum).name)
    raise SystemExit(0)
