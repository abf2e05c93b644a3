"""``auh-bench scaling``: how the cost of a SIL survey grows with its area.

For each open area (100 x 60, 200 x 150, 400 x 300 and 1000 x 1000 m by default, no obstacles,
lanes north-south, the start 4 m east and 2 m north of the south-west corner, the paper's swath)
the benchmark writes the scenario, flies it with ``auh-sil run --no-plots`` (both real processes,
sampled for their peak RSS and CPU as ``auh-bench sil`` does, :func:`bench.silbench.mission`),
then builds the report again in a child process of its own, twice: ``report.json`` alone and
with the pictures. Each child's wall time is its own clock around the work (imports included),
its peak RSS the kernel's (``os.wait4``).

The child role, ``python -m bench.scaling report RUN_DIR SCENARIO [--plots]``, prints one JSON
line.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from bench import context, procs
from bench.table import render

SIZES: tuple[tuple[float, float], ...] = (
    (100.0, 60.0),
    (200.0, 150.0),
    (400.0, 300.0),
    (1000.0, 1000.0),
)
"""The open areas measured, (east, north) metres."""
REPORT_GOAL_S = 5.0
"""Issue 14: the report of a 400 x 300 m mission in at most 5 s ..."""
REPORT_GOAL_MB = 200.0
"""... and 200 MB peak."""
GOAL_SIZE = (400.0, 300.0)

SCENARIO = """# {name}: an open area written by auh-bench scaling (no obstacles).
name = "{name}"
seed = 1

[area]
width_m = {width:g}
height_m = {height:g}

[start]
x_m = 4.0
y_m = 2.0
heading_deg = 0.0

[coverage]
swath_m = 5.0
overlap = 0.2
lane_heading_deg = 0.0
"""


def scenario_text(width_m: float, height_m: float) -> str:
    """The scenario file of one open area."""
    return SCENARIO.format(name=f"open-{width_m:g}x{height_m:g}", width=width_m, height=height_m)


def build_report(run_dir: Path, scenario: str, plots: bool) -> dict[str, Any]:
    """The child's work: read the run, score it, write report.json (and the pictures)."""
    started = time.perf_counter()
    from sim import load_scenario, report

    loaded = load_scenario(scenario)
    run = report.load_run(run_dir)
    built, covered = report.score(run, loaded, wall_s=0.0, b2_restarts=0)
    report.write_report(run_dir, built)
    pictures = 0
    if plots:
        from sim import plots as drawing

        pictures = len(drawing.draw_all(run_dir, loaded, run, covered))
    return {
        "wall_s": time.perf_counter() - started,
        "coverage_fraction": built["coverage_fraction"],
        "coverage_fraction_reachable": built["coverage_fraction_reachable"],
        "steps": built["steps"],
        "pictures": pictures,
    }


def report_child(run_dir: Path, scenario: str, plots: bool, timeout_s: float) -> dict[str, Any]:
    """Build the report in a child process; its figures and the kernel's peak RSS."""
    argv = procs.python_module("bench.scaling", "report", str(run_dir), scenario)
    if plots:
        argv.append("--plots")
    log = run_dir.parent / f"{run_dir.name}-report{'-plots' if plots else ''}.log"
    child = procs.spawn(argv, log_path=log, stdout=subprocess.PIPE)
    assert child.stdout is not None
    out = child.stdout.read()
    child.stdout.close()
    usage = procs.reap(child, timeout_s=timeout_s)
    if usage.returncode != 0:
        raise procs.ChildError(
            f"report of {run_dir} exited with {usage.returncode}:\n{procs.log_tail(log)}"
        )
    result: dict[str, Any] = json.loads(out)
    result["peak_rss_mb"] = usage.peak_rss_mb
    result["cpu_s"] = usage.cpu_s
    return result


def measure(width_m: float, height_m: float, workdir: Path, timeout_s: float) -> dict[str, Any]:
    """One area: the flight and both reports."""
    name = f"open-{width_m:g}x{height_m:g}"
    scenario = workdir / f"{name}.toml"
    scenario.write_text(scenario_text(width_m, height_m), encoding="utf-8")
    run_dir = workdir / name
    from bench import silbench  # psutil and the sampler: only when measuring

    flown = silbench.mission(str(scenario), run_dir, timeout_s)
    alone = report_child(run_dir, str(scenario), plots=False, timeout_s=timeout_s)
    drawn = report_child(run_dir, str(scenario), plots=True, timeout_s=timeout_s)
    return {
        "area_m": [width_m, height_m],
        "area_m2": width_m * height_m,
        "completed": flown["completed"],
        "mission_time_s": flown["mission_time_s"],
        "b1_steps": flown["b1_steps"],
        "b1_wall_s": flown["sil_wall_s"],
        "b1_loop_wall_s": flown["loop_wall_s"],
        "b1_cpu_s": flown["b1_cpu_s"],
        "b1_peak_rss_mb": flown["b1_peak_rss_mb"],
        "b2_cpu_s": flown["b2_cpu_s"],
        "b2_peak_rss_mb": flown["b2_peak_rss_mb"],
        "report_s": alone["wall_s"],
        "report_peak_rss_mb": alone["peak_rss_mb"],
        "report_plots_s": drawn["wall_s"],
        "report_plots_peak_rss_mb": drawn["peak_rss_mb"],
        "coverage_fraction": alone["coverage_fraction"],
        "coverage_fraction_reachable": alone["coverage_fraction_reachable"],
    }


def run(
    sizes: Sequence[tuple[float, float]] = SIZES,
    timeout_s: float = 3600.0,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """The ``auh-bench scaling`` JSON: one row per area, in the order given."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="auh-bench-scaling-") as tmp:
        for width_m, height_m in sizes:
            if progress is not None:
                progress(f"scaling: flying {width_m:g} x {height_m:g} m")
            rows.append(measure(width_m, height_m, Path(tmp), timeout_s))
    return {"rows": rows, "context": context.capture()}


def goal(result: dict[str, Any]) -> tuple[str, bool] | None:
    """The report goal, judged on the 400 x 300 m row (None when it was not measured)."""
    for row in result["rows"]:
        if tuple(row["area_m"]) == GOAL_SIZE:
            met = row["report_s"] <= REPORT_GOAL_S and row["report_peak_rss_mb"] <= REPORT_GOAL_MB
            text = (
                f"report of 400 x 300 m: {row['report_s']:.2f} s, "
                f"{row['report_peak_rss_mb']:.0f} MB peak (goal <= {REPORT_GOAL_S:g} s, "
                f"<= {REPORT_GOAL_MB:g} MB): {'met' if met else 'NOT met'}"
            )
            return text, met
    return None


def report(result: dict[str, Any]) -> str:
    """The human table: one row per area."""
    headers = [
        "area m",
        "mission s",
        "steps",
        "B1 wall s",
        "B1 CPU s",
        "B1 MB",
        "B2 CPU s",
        "B2 MB",
        "report s",
        "report MB",
        "+plots s",
        "+plots MB",
        "coverage",
    ]
    rows = [
        [
            f"{r['area_m'][0]:g} x {r['area_m'][1]:g}",
            r["mission_time_s"],
            r["b1_steps"],
            r["b1_wall_s"],
            r["b1_cpu_s"],
            r["b1_peak_rss_mb"],
            r["b2_cpu_s"],
            r["b2_peak_rss_mb"],
            r["report_s"],
            r["report_peak_rss_mb"],
            r["report_plots_s"],
            r["report_plots_peak_rss_mb"],
            f"{r['coverage_fraction']:.4f}",
        ]
        for r in result["rows"]
    ]
    ctx = result["context"]
    lines = [
        "auh-bench scaling: open areas, ideal profile; B1 wall is auh-sil's (start to exit),"
        " the report is rebuilt in a child process (imports included)",
        render(headers, rows, digits=1),
    ]
    judged = goal(result)
    if judged is not None:
        lines.append(judged[0])
    lines.append(f"machine: {ctx['cpu_model']}, {ctx['cpu_count']} CPUs, Python {ctx['python']}")
    return "\n".join(lines)


def parse_size(text: str) -> tuple[float, float]:
    """``WIDTHxHEIGHT`` in metres, e.g. ``400x300``."""
    try:
        width, height = (float(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT in metres, got {text!r}") from None
    if not (20.0 <= width <= 5000.0 and 20.0 <= height <= 5000.0):
        raise argparse.ArgumentTypeError(f"each side must be 20..5000 m, got {text!r}")
    return width, height


def main(argv: list[str] | None = None) -> int:
    """The child role: ``report RUN_DIR SCENARIO [--plots]``."""
    parser = argparse.ArgumentParser(prog="python -m bench.scaling")
    sub = parser.add_subparsers(dest="role", required=True)
    child = sub.add_parser("report", help="build one run's report and print its figures")
    child.add_argument("run_dir", type=Path)
    child.add_argument("scenario")
    child.add_argument("--plots", action="store_true")
    args = parser.parse_args(argv)
    print(json.dumps(build_report(args.run_dir, args.scenario, args.plots)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
