"""``auh-sil worlds FAMILY --seed N --out FILE.toml [--plot] [--set KEY=VALUE ...]``.

Writes one world as a scenario file (a header comment names the family, the seed and the knobs
given), and with ``--plot`` its picture beside it (``FILE.png``). ``auh-sil`` wires this in
with :func:`add_parser` and :func:`run`; ``python -m sim.worlds.cli`` runs it alone.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from protocol.tomlconf import ConfigError
from sim.scenario import dumps_scenario, load_scenario
from sim.worlds import DESCRIPTIONS, FAMILIES, generate
from sim.worlds.base import knob_names
from sim.worlds.generate import MODULES

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

EXIT_OK = 0
EXIT_USAGE = 2
"""As ``auh-sil``'s: 2 for a bad argument, a bad knob or a file that cannot be written."""


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Add the ``worlds`` command to ``auh-sil``'s subparsers; returns its parser."""
    knobs = "\n".join(
        f"  {family}: {DESCRIPTIONS[family]}; knobs: "
        + ", ".join(knob_names(MODULES[family].Knobs))
        for family in FAMILIES
    )
    parser: argparse.ArgumentParser = subparsers.add_parser(
        "worlds",
        help="write a random world as a scenario file",
        description="Write one random world of a family as a scenario file.",
        epilog="families:\n" + knobs,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("family", choices=FAMILIES, help="the family of worlds")
    parser.add_argument("--seed", type=int, required=True, help="which world of the family")
    parser.add_argument("--out", type=Path, required=True, help="the scenario file to write")
    parser.add_argument("--plot", action="store_true", help="also draw it as FILE.png")
    parser.add_argument(
        "--set",
        dest="knobs",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a family knob (repeatable), e.g. --set count=5 --set width_m=120",
    )
    return parser


def parse_knobs(items: list[str]) -> dict[str, Any]:
    """``KEY=VALUE`` strings as knobs, each value read as a TOML value ("5" -> 5, "true" ->
    True, '["traps", "gaps"]' -> a list; anything else stays a string)."""
    out: dict[str, Any] = {}
    for item in items:
        key, eq, text = item.partition("=")
        if not eq or not key.strip():
            raise ConfigError(f"--set {item}: expected KEY=VALUE")
        try:
            value: Any = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out[key.strip()] = value
    return out


def header(family: str, seed: int, knobs: dict[str, Any], name: str) -> str:
    """The file's opening comment: what made it, and how to make it again."""
    given = ", ".join(f"{k}={v!r}" for k, v in knobs.items()) or "none (the family's defaults)"
    sets = "".join(f" --set {k}={_toml(v)}" for k, v in knobs.items())
    return (
        f"# {name}: a random world of the family {family!r} ({DESCRIPTIONS[family]}), "
        f"seed {seed}.\n"
        f"# knobs: {given}\n"
        f"# made by: auh-sil worlds {family} --seed {seed}{sets} --out FILE.toml\n\n"
    )


def _toml(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, (list, tuple)):
        return "[" + ",".join(_toml(v) for v in value) + "]"
    return str(value)


def run(args: argparse.Namespace) -> int:
    """Write the world ``args`` asks for; 0 on success, 2 with a message on a bad knob."""
    try:
        knobs = parse_knobs(args.knobs)
        scenario = generate(args.family, args.seed, **knobs)
    except ConfigError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    out: Path = args.out
    text = header(args.family, args.seed, knobs, scenario.name)
    text += dumps_scenario(scenario, defaults=False)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text, encoding="utf-8")
    except OSError as exc:
        print(f"error: {out}: cannot write ({exc.strerror})", file=sys.stderr)
        return EXIT_USAGE
    # Read back what was written, so a file that would not load is never left looking fine.
    written = load_scenario(out)
    print(
        f"{scenario.name}: {len(written.world.obstacles)} obstacles, "
        f"area {_extent(written)}, written to {out}"
    )
    if args.plot:
        from sim.worlds.plot import save_world_png

        png = save_world_png(written, out.with_suffix(".png"))
        print(f"picture: {png}")
    return EXIT_OK


def _extent(scenario: Any) -> str:
    xs = [p[0] for p in scenario.world.area]
    ys = [p[1] for p in scenario.world.area]
    return f"{max(xs) - min(xs):g} x {max(ys) - min(ys):g} m"


def main(argv: list[str] | None = None) -> int:
    """``python -m sim.worlds.cli FAMILY ...``: the command on its own."""
    parser = argparse.ArgumentParser(prog="auh-sil")
    add_parser(parser.add_subparsers(dest="command", required=True))
    return run(parser.parse_args(["worlds", *(sys.argv[1:] if argv is None else argv)]))


if __name__ == "__main__":
    raise SystemExit(main())
