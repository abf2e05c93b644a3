"""controller_b1.echoes: confirmed echoes, and the queries guarded motion and the mission ask."""

from __future__ import annotations

import math

import pytest

from controller_b1.echoes import EchoMap


def test_one_echo_is_not_confirmed_and_a_second_from_the_same_place_is() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    assert not echoes.add(10.1, 10.1)
    assert not echoes.confirmed_within(10.0, 10.0, 5.0)
    assert echoes.add(10.4, 10.3)  # the next cell over: the same 3 x 3 block
    assert echoes.confirmed_within(10.0, 10.0, 5.0)


def test_echoes_far_apart_confirm_nothing() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    for k in range(20):
        echoes.add(3.0 * k, 0.0)  # 3 m apart: scattered noise, never twice in one place
    assert echoes.confirmed_cells() == []


def test_the_nearest_confirmed_cell_is_found_within_the_radius_only() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=2)
    echoes.add(20.2, 0.2)
    echoes.add(20.3, 0.1)
    assert echoes.nearest_confirmed_m(14.0, 0.25, 7.0) == pytest.approx(6.25)
    assert echoes.nearest_confirmed_m(12.0, 0.25, 7.0) == math.inf
    assert not echoes.confirmed_within(12.0, 0.25, 7.0)


def test_the_map_is_bounded() -> None:
    echoes = EchoMap(cell_m=0.5, confirm_hits=1, max_cells=3)
    for k in range(10):
        echoes.add(float(k), 0.0)
    assert len(echoes) == 3
