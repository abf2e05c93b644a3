"""protocol.tomlconf: frozen dataclasses from TOML, every key checked, errors naming the key."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import pytest

from protocol.tomlconf import ConfigError, build, field, load


@dataclass(frozen=True)
class Inner:
    range_m: float = field(15.0, min=0.0, min_exclusive=True)
    mode: str = field("fast", choices=("fast", "slow"))


@dataclass(frozen=True)
class Outer:
    endpoint: str = "tcp://127.0.0.1:5555"
    count: int = field(3, min=1, max=10)
    inner: Inner = field(Inner())
    pair: tuple[float, float] = (1.0, 2.0)


def test_defaults_and_values_are_read() -> None:
    config = build(Outer, {"count": 4, "inner": {"range_m": 12}}, "b.toml")
    assert config == Outer(count=4, inner=Inner(range_m=12.0))
    assert isinstance(config.inner.range_m, float)


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ({"cuont": 4}, "b.toml: cuont: unknown key"),
        ({"inner": {"rnage_m": 1.0}}, "b.toml: inner.rnage_m: unknown key"),
        ({"count": "4"}, "b.toml: count: expected an integer, got '4'"),
        ({"count": True}, "b.toml: count: expected an integer, got True"),
        ({"count": 11}, "b.toml: count: must be <= 10, got 11"),
        ({"count": 0}, "b.toml: count: must be >= 1, got 0"),
        ({"inner": {"range_m": 0.0}}, "b.toml: inner.range_m: must be > 0.0, got 0.0"),
        ({"inner": {"mode": "warp"}}, "b.toml: inner.mode: expected one of fast, slow, got 'warp'"),
        ({"inner": 5}, "b.toml: inner: expected a table, got 5"),
        ({"pair": [1.0]}, "b.toml: pair: expected 2 values, got 1"),
        ({"endpoint": 5}, "b.toml: endpoint: expected a string, got 5"),
    ],
)
def test_bad_tables_name_file_key_and_problem(table: dict[str, object], message: str) -> None:
    with pytest.raises(ConfigError) as caught:
        build(Outer, table, "b.toml")
    assert str(caught.value) == message


def test_load_reports_missing_files_and_syntax_errors(tmp_path: Path) -> None:
    with pytest.raises(ConfigError, match=r"nope.toml: no such file$"):
        load(Outer, tmp_path / "nope.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("count = = 3\n")
    with pytest.raises(ConfigError, match=r"broken.toml: not valid TOML"):
        load(Outer, broken)
    good = tmp_path / "good.toml"
    good.write_text('count = 5\n[inner]\nmode = "slow"\n')
    assert load(Outer, good) == Outer(count=5, inner=Inner(mode="slow"))
