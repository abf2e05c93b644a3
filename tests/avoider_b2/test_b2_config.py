"""avoider_b2.config: B2Config from TOML, defaults documented, every bad key named."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import pytest

from avoider_b2.config import (
    B2Config,
    B2SecurityConfig,
    GridConfig,
    VfhConfig,
    load_config,
    with_overrides,
)
from protocol.tomlconf import ConfigError


def test_no_file_means_the_documented_defaults() -> None:
    """GIVEN no config file WHEN loaded THEN loopback, the grid and the thresholds are the
    defaults the docstring explains."""
    config = load_config(None)
    assert config.bind == "tcp://127.0.0.1:5555" and config.log_level == "info"
    assert (config.grid.cell_m, config.grid.cells, config.grid.window_cells) == (0.5, 128, 61)
    assert (config.grid.echo_increment, config.grid.free_decrement) == (3, 1)
    assert config.grid.certainty_max == 15
    assert (config.vfh.tau_low, config.vfh.tau_high, config.vfh.magnitude_a) == (100, 200, 10)
    assert (config.vfh.mu1, config.vfh.mu2, config.vfh.mu3, config.vfh.s_max) == (5, 2, 2, 16)


def test_every_field_documents_its_default() -> None:
    """GIVEN the config dataclasses WHEN their fields are listed
    THEN each one but the nested tables carries a doc saying why its default is what it is."""
    for cls in (B2Config, GridConfig, VfhConfig, B2SecurityConfig):
        for f in dataclasses.fields(cls):
            if f.name in ("grid", "vfh", "security"):
                continue
            assert len(f.metadata.get("doc", "")) > 10, f"{cls.__name__}.{f.name}"


def test_a_file_overrides_what_it_names(tmp_path: Path) -> None:
    """GIVEN a file setting the bind address, the cell size and tau_high
    WHEN loaded THEN those take the file's values and the rest keep their defaults."""
    path = tmp_path / "b2.toml"
    path.write_text('bind = "tcp://0.0.0.0:6000"\n[grid]\ncell_m = 0.25\n[vfh]\ntau_high = 300\n')
    config = load_config(path)
    assert config.bind == "tcp://0.0.0.0:6000"
    assert config.grid == GridConfig(cell_m=0.25)
    assert config.vfh == VfhConfig(tau_high=300.0)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("bnid = 'x'\n", "bnid: unknown key"),
        ("[grid]\ncell_size = 1.0\n", "grid.cell_size: unknown key"),
        ("[vfh]\ntau_high = -1.0\n", "vfh.tau_high: must be >= 0.0, got -1.0"),
        ("[grid]\ncell_m = 10.0\n", "grid.cell_m: must be <= 5.0, got 10.0"),
        ("[grid]\nwindow_cells = 60\n", "grid: window_cells: must be odd, got 60"),
        ("[grid]\ncells = 32\n", "grid: window_cells: must be <= cells (32), got 61"),
        (
            "[vfh]\ntau_low = 300.0\n",
            "vfh: tau_low: must be <= tau_high (200), got 300",
        ),
        ("session_idle_s = 0\n", "session_idle_s: must be > 0.0, got 0.0"),
        (
            "log_level = 'loud'\n",
            "log_level: expected one of debug, info, warning, error, got 'loud'",
        ),
        (
            "bind = 'udp://1.2.3.4:5'\n",
            "top level: bind: expected tcp://HOST:PORT, got 'udp://1.2.3.4:5'",
        ),
        (
            "bind = 'tcp://127.0.0.1:99999'\n",
            "top level: bind: expected a port in 0-65535, got '99999'",
        ),
    ],
)
def test_bad_files_name_the_key(tmp_path: Path, text: str, message: str) -> None:
    """GIVEN a config with a typo or a value out of range WHEN loaded
    THEN ConfigError names the file and the key, and says what is wrong."""
    path = tmp_path / "b2.toml"
    path.write_text(text)
    with pytest.raises(ConfigError) as caught:
        load_config(path)
    assert str(caught.value) == f"{path}: {message}"


def test_the_command_line_overrides_bind_and_log_level() -> None:
    """GIVEN defaults and ``--bind tcp://127.0.0.1:0 --log-level debug``, then a bad --bind
    WHEN applied THEN the first replaces both values, the second is a ConfigError naming it."""
    args = argparse.Namespace(bind="tcp://127.0.0.1:0", log_level="debug")
    config = with_overrides(B2Config(), args)
    assert (config.bind, config.log_level) == ("tcp://127.0.0.1:0", "debug")
    assert config.grid == GridConfig()
    with pytest.raises(ConfigError, match=r"^--bind: expected tcp://HOST:PORT, got 'localhost'$"):
        with_overrides(B2Config(), argparse.Namespace(bind="localhost", log_level=None))
