"""sim.campaign.progress: the campaign's progress line and its ETA, on a clock the test steps."""

from __future__ import annotations

import io

from sim.campaign.progress import CampaignProgress, eta_text


def _row(status: str = "ok", collisions: int = 0, coverage: float = 1.0) -> dict:
    return {"exit_status": status, "collisions": collisions, "coverage": coverage}


def test_eta_text() -> None:
    assert [eta_text(s) for s in (None, 0.4, 59, 200, 3720)] == ["?", "0s", "59s", "3m20s", "1h02m"]


def test_progress_counts_and_eta_from_this_invocations_pace() -> None:
    """GIVEN 10 missions, 2 done before (one failed) WHEN 2 more finish 4 s apart at 4 s each
    THEN the line says 4/10, 1 failed, their collisions, the median coverage and 6 x 4 s ETA."""
    now = [100.0]
    stream = io.StringIO()
    progress = CampaignProgress(
        stream, 10, [_row("failed"), _row(coverage=0.9)], tty=True, clock=lambda: now[0], width=10
    )
    now[0] = 104.0
    progress.update(_row(collisions=2, coverage=0.5))
    now[0] = 108.0
    progress.update(_row(coverage=0.95))
    line = progress.line(now[0])
    assert line == ("[####------] 4/10 (1 failed) collisions 2, median coverage 90.0%, ETA 24s")
    assert stream.getvalue().count("\r\x1b[2K") == 2


def test_plain_progress_prints_now_and_then_and_at_the_end() -> None:
    """GIVEN no terminal WHEN missions finish every second THEN a line every 10 s and the last."""
    now = [0.0]
    stream = io.StringIO()
    progress = CampaignProgress(stream, 25, tty=False, clock=lambda: now[0])
    for _ in range(25):
        now[0] += 1.0
        progress.update(_row())
    lines = stream.getvalue().splitlines()
    assert [line.split("] ")[1].split(" ")[0] for line in lines] == ["10/25", "20/25", "25/25"]
