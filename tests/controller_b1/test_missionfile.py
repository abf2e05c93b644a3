"""The mission file: what it yields, and the exact error for each bad input."""

from __future__ import annotations

from pathlib import Path

import pytest

from controller_b1.missionfile import load_mission_file
from protocol.tomlconf import ConfigError

GOOD = """
name = "harbour"
swath_m = 5.0
overlap = 0.25
area = [[0.0, 0.0], [100.0, 0.0], [100.0, 60.0], [0.0, 60.0], [0.0, 0.0]]
start = [5.0, 5.0]
[datum]
lat_deg = 59.9
lon_deg = 10.7
[[nogo]]
name = "pier"
polygon = [[10, 10], [20, 10], [20, 20]]
"""


def write(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "mission.toml"
    path.write_text(text)
    return path


def test_a_good_file_gives_the_spec_the_datum_and_the_zones(tmp_path: Path) -> None:
    mission = load_mission_file(write(tmp_path, GOOD))
    assert mission.spec.name == "harbour"
    assert mission.spec.area_points == ((0, 0), (100, 0), (100, 60), (0, 60))  # ring closed
    assert (mission.spec.start_x_m, mission.spec.start_y_m) == (5.0, 5.0)
    assert mission.spec.overlap == 0.25 and mission.spec.target is None
    assert mission.datum is not None and mission.datum.projection == "ltp"
    assert [z.name for z in mission.nogo] == ["pier"]
    assert mission.spec.nogo_zones == (((10, 10), (20, 10), (20, 20)),)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (("swath_m = 5.0", "swath = 5.0"), "swath: unknown key"),
        (("swath_m = 5.0", "swath_m = -1.0"), "swath_m: must be > 0, got -1.0"),
        (("overlap = 0.25", "overlap = 1.0"), "overlap: must be in [0, 1), got 1.0"),
        (("[100.0, 60.0], [0.0, 60.0], [0.0, 0.0]]", "]"), "area: needs at least 3 points, got 2"),
        (
            ("[100.0, 60.0], [0.0, 60.0]", "[0.0, 60.0], [100.0, 60.0]"),
            "area: edges 1 and 3 cross (self-intersecting)",
        ),
        (("lat_deg = 59.9", "lat_deg = 91.0"), "datum.lat_deg: must be in [-90, 90], got 91.0"),
        (('name = "pier"', 'name = "pier"\nheight = 3'), "nogo[0].height: unknown key"),
        (
            ("[[10, 10], [20, 10], [20, 20]]", "[[210, 10], [220, 10], [220, 20]]"),
            "nogo[0].polygon: zone 'pier' lies outside the area",
        ),
        (("start = [5.0, 5.0]", 'start = "here"'), "start: expected [x, y] in metres, got 'here'"),
    ],
)
def test_each_bad_input_names_its_key(
    tmp_path: Path, change: tuple[str, str], message: str
) -> None:
    path = write(tmp_path, GOOD.replace(*change))
    with pytest.raises(ConfigError) as caught:
        load_mission_file(path)
    assert str(caught.value) == f"{path}: {message}"
