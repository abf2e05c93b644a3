"""sim.display: B1's progress lines parsed, and what auh-sil shows of them."""

from __future__ import annotations

import io

from sim.display import Display, Progress, parse_progress, progress_bar


def test_parse_progress_reads_b1_progress_lines_only() -> None:
    """GIVEN B1's progress line and other log lines
    WHEN parsed
    THEN the progress line gives waypoint, total, mode and sim time; the others give None."""
    line = "auh-b1 INFO progress waypoint=3/17 mode=cruise t_s=123.4"
    assert parse_progress(line) == Progress(3, 17, "cruise", 123.4)
    assert parse_progress("auh-b1 DEBUG mode cruise -> sweep t_s=12.00") is None
    assert parse_progress("auh-b1 INFO waypoint 3 reached at t_s=1.0") is None


def test_progress_bar_fills_by_waypoints_done() -> None:
    """GIVEN 5 of 20 waypoints WHEN drawn 20 wide THEN a quarter of the bar is filled."""
    bar = progress_bar(Progress(5, 20, "avoid", 61.25), width=20)
    assert bar == "[#####---------------] waypoint 5/20 avoid   t=61.2 s"
    assert progress_bar(Progress(0, 0, "hold", 0.0), width=4).startswith("[----]")


def test_display_prints_one_plain_line_per_waypoint_when_not_a_terminal() -> None:
    """GIVEN a plain stream WHEN progress repeats a waypoint THEN one line per waypoint shows;
    on a terminal the bar is redrawn in place and a message starts on a fresh line."""
    plain = io.StringIO()
    display = Display(plain, tty=False)
    for p in (Progress(1, 3, "cruise", 1.0), Progress(1, 3, "sweep", 2.0)):
        display.progress(p)
    display.progress(Progress(2, 3, "cruise", 3.0))
    assert plain.getvalue().splitlines() == [
        "auh-sil progress waypoint=1/3 mode=cruise t_s=1.0",
        "auh-sil progress waypoint=2/3 mode=cruise t_s=3.0",
    ]
    term = io.StringIO()
    display = Display(term, tty=True)
    display.progress(Progress(1, 3, "cruise", 1.0))
    display.message("b2 exited")
    assert term.getvalue().startswith("\r\x1b[2K[")
    assert term.getvalue().endswith("\nauh-sil b2 exited\n")
