"""The mission list of a campaign, from its command line: pure (no processes, no clocks).

A campaign is worlds x seeds x one profile. A world is a built-in scenario (by name), a scenario
file (its text travels with the mission, so a cluster worker needs no shared file system) or a
random world ``generate(family, world_seed)`` from :mod:`sim.worlds`, generated where it is flown.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from protocol.tomlconf import ConfigError
from sim import profiles
from sim.scenario import builtin_names, scenario_path

PROFILES = profiles.NAMES
"""The sim profiles (``ideal``: the paper's sensor; ``realistic``; ``aided``: position fixes)."""

KEEP_CHOICES = ("small", "all")
"""``--keep``: ``small`` keeps each mission's report, logs' tails and small records; ``all`` also
the trajectory, the truth track and the histograms."""

_ID_UNSAFE = re.compile(r"[^A-Za-z0-9_.-]+")


@dataclass(frozen=True)
class Mission:
    """One mission: what to fly, picklable for the pool and for Dask.

    ``world`` names the world in the CSV (the built-in's name, the file's stem, or
    ``family-NNNN``; the CSV's family is the one a ``mixed`` world drew). Exactly one of
    ``builtin``, ``scenario_text`` and ``family`` says where the world comes from
    (``world_seed`` goes with ``family``)."""

    id: str
    world: str
    seed: int
    profile: str
    family: str = ""
    world_seed: int | None = None
    builtin: str | None = None
    scenario_text: str | None = None


@dataclass(frozen=True)
class Runner:
    """How one SIL mission is flown: ``sim.sil.RunOptions`` and ``sim.sil.run_mission``, handed
    in by the command that runs the campaign. ``auh-sil`` imports this package for its
    ``campaign`` subcommand, so this package must not import ``sim.sil`` back (no import
    cycles); both pickle by reference, so a pool or Dask worker imports them itself."""

    options: Callable[..., Any]
    run: Callable[..., dict[str, Any]]


@dataclass(frozen=True)
class Settings:
    """What every mission of a campaign shares. Config files travel as their text; ``runner``
    is not a parameter of the campaign (it is how, not what, missions fly)."""

    runner: Runner | None = None
    profile: str = "ideal"
    timeout_s: float | None = None
    keep: str = "small"
    b1_config_text: str | None = None
    b2_config_text: str | None = None


def parse_numbers(text: str, option: str) -> list[int]:
    """``"1-50"``, ``"3"``, ``"1,4,7-9"`` -> the numbers in the order given, each once. A bad
    piece is a :class:`ConfigError` naming ``option`` and the piece."""
    numbers: list[int] = []
    for piece in text.split(","):
        piece = piece.strip()
        match = re.fullmatch(r"(\d+)(?:-(\d+))?", piece)
        if match is None:
            raise ConfigError(f"{option}: {piece!r} is not N or N-M (non-negative integers)")
        low = int(match.group(1))
        high = int(match.group(2)) if match.group(2) is not None else low
        if high < low:
            raise ConfigError(f"{option}: {piece!r} runs backwards")
        numbers += [n for n in range(low, high + 1) if n not in numbers]
    return numbers


def parse_seeds(text: str) -> list[int]:
    """``--seeds``: :func:`parse_numbers`."""
    return parse_numbers(text, "--seeds")


def parse_worlds(text: str) -> list[int]:
    """``--worlds``: a bare ``N`` is worlds 1..N (a campaign's first N worlds); a range or a
    list (``"201-300"``, ``"41,79"``) names the worlds themselves, so that worlds no campaign
    has flown yet can be flown without the ones before them. World seeds start at 1."""
    text = text.strip()
    if re.fullmatch(r"\d+", text):
        count = int(text)
        if count < 1:
            raise ConfigError(f"--worlds: must be at least 1, got {count}")
        return list(range(1, count + 1))
    worlds = parse_numbers(text, "--worlds")
    if 0 in worlds:
        raise ConfigError("--worlds: world seeds start at 1, got 0")
    return worlds


def mission_id(world: str, seed: int) -> str:
    """The mission's directory name under ``OUT/missions/``: ``<world>-s<seed>``, with anything
    that is not a plain file-name character replaced."""
    return f"{_ID_UNSAFE.sub('_', world)}-s{seed}"


def _world_sources(names: Sequence[str]) -> list[tuple[str, str | None, str | None]]:
    """(world label, built-in name or None, scenario text or None) for each of ``--scenarios``;
    a file is read now, a missing one or an unknown name is a :class:`ConfigError`."""
    sources: list[tuple[str, str | None, str | None]] = []
    builtins = set(builtin_names())
    for name in names:
        if name in builtins:
            sources.append((name, name, None))
            continue
        path = scenario_path(name)
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as exc:
            raise ConfigError(f"--scenarios: {name}: cannot read ({exc.strerror})") from None
        sources.append((Path(name).stem, None, text))
    labels = [label for label, _, _ in sources]
    duplicated = sorted({label for label in labels if labels.count(label) > 1})
    if duplicated:
        raise ConfigError(f"--scenarios: two worlds named {', '.join(duplicated)}")
    return sources


def scenario_missions(names: Sequence[str], seeds: Sequence[int], profile: str) -> list[Mission]:
    """Every ``--scenarios`` world with every seed, world-major."""
    missions = []
    for label, builtin, text in _world_sources(names):
        for seed in seeds:
            missions.append(
                Mission(
                    id=mission_id(label, seed),
                    world=label,
                    seed=seed,
                    profile=profile,
                    builtin=builtin,
                    scenario_text=text,
                )
            )
    return missions


def family_missions(
    family: str,
    worlds: Sequence[int],
    seeds: Sequence[int],
    profile: str,
    families: Sequence[str],
) -> list[Mission]:
    """The worlds ``worlds`` (world seeds, :func:`parse_worlds`) of ``family``, each with every
    seed. ``families`` are the known ones (``sim.worlds.FAMILIES``)."""
    if family not in families:
        raise ConfigError(f"--family: unknown family {family!r} (known: {', '.join(families)})")
    missions = []
    for world_seed in worlds:
        label = f"{family}-{world_seed:04d}"
        for seed in seeds:
            missions.append(
                Mission(
                    id=mission_id(label, seed),
                    world=label,
                    seed=seed,
                    profile=profile,
                    family=family,
                    world_seed=world_seed,
                )
            )
    return missions


def parameters(missions: Sequence[Mission], settings: Settings) -> dict[str, Any]:
    """What makes two campaigns the same campaign, for ``campaign.json``: the missions and the
    settings that change their outcome. Not the executor, the job count or the output options
    that do not change a mission's result."""
    return {
        "missions": [asdict(m) for m in missions],
        "profile": settings.profile,
        "timeout_s": settings.timeout_s,
        "keep": settings.keep,
        "b1_config_text": settings.b1_config_text,
        "b2_config_text": settings.b2_config_text,
    }
