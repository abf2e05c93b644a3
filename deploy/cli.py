"""``auh-deploy``: stage and push a release to the boards (B1 i.MX6Q ARMv7, B2 Jetson aarch64).

``stage`` builds the wheel from the source tree and lays out, under a directory, exactly the files a
board gets (:mod:`deploy.stage`, :mod:`deploy.wheel`). ``push`` stages, copies the tree to the board
with rsync over ssh, runs the recipe there and restarts the unit; ``rollback`` makes the previous
release current again (:mod:`deploy.push`). ``--dry-run`` prints every command and runs none.
``keys`` makes the boards' CURVE key pairs (:mod:`deploy.keys`).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from deploy import BOARDS, DeployError
from deploy.push import push, rollback
from deploy.stage import find_source_tree, stage
from protocol.version import add_version_argument

EXIT_OK = 0
EXIT_FAILED = 1
"""A deploy step that failed (the message names it); a bad option exits 2 (argparse's usage
error)."""


def _parser() -> argparse.ArgumentParser:
    description = __doc__.splitlines()[0].replace("``", "")  # help is plain text, not reST
    parser = argparse.ArgumentParser(prog="auh-deploy", description=description)
    add_version_argument(parser)
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def board_options(p: argparse.ArgumentParser) -> None:
        p.add_argument("--board", required=True, choices=BOARDS)
        p.add_argument("--source", type=Path, help="source tree (default: this project's)")

    p = sub.add_parser("stage", help="build the wheel and lay out what a board gets")
    board_options(p)
    p.add_argument("--root", required=True, type=Path, help="new or empty directory")
    p.add_argument("--config", type=Path, help="config to ship (default: deploy/config/BOARD.toml)")
    p.add_argument("--wheel", type=Path, help="ship this wheel instead of building one")

    p = sub.add_parser("push", help="stage, copy to the board, install, restart the unit")
    board_options(p)
    p.add_argument("--host", required=True, help="USER@ADDRESS of the board (ssh)")
    p.add_argument("--root", type=Path, help="stage here (default: build/auh-deploy/BOARD)")
    p.add_argument("--config", type=Path, help="config to ship (default: deploy/config/BOARD.toml)")
    p.add_argument("--dry-run", action="store_true", help="print every command, run none")

    p = sub.add_parser("rollback", help="make the previous release current and restart the unit")
    p.add_argument("--board", required=True, choices=BOARDS)
    p.add_argument("--host", required=True, help="USER@ADDRESS of the board (ssh)")
    p.add_argument("--dry-run", action="store_true", help="print every command, run none")

    p = sub.add_parser("keys", help="CURVE key pairs for the B1-B2 link, laid out per board")
    p.add_argument("--out", required=True, type=Path, help="directory to write the keys into")
    p.add_argument(
        "--board",
        default="both",
        choices=(*BOARDS, "both"),
        help="make a pair for this board only (rotation), or both (default)",
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    if args.command == "keys":
        from deploy import keys

        boards = BOARDS if args.board == "both" else (args.board,)
        try:
            made = keys.generate(args.out, boards)
        except (keys.KeysError, OSError) as exc:
            print(f"auh-deploy: {exc}", file=sys.stderr)
            return EXIT_FAILED
        sys.stdout.write(keys.instructions(args.out, made))
        return EXIT_OK
    try:
        if args.command == "stage":
            source = args.source or find_source_tree()
            release = stage(args.board, args.root, source, args.config, args.wheel)
            print(f"staged {args.board} release {release} under {args.root}")
        elif args.command == "push":
            push(args.board, args.host, args.source, args.root, args.config, args.dry_run)
        else:
            rollback(args.board, args.host, args.dry_run)
    except DeployError as exc:
        print(f"auh-deploy: {exc}", file=sys.stderr)
        return EXIT_FAILED
    return EXIT_OK
