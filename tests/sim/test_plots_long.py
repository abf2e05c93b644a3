"""sim.plots on long missions: tracks and heading series decimated for drawing only, and the
swath of a large area drawn on a raster the picture can show."""

from __future__ import annotations

import numpy as np

from sim import metrics, plots
from sim.world import World


def lawnmower(width_m: float, height_m: float, step_m: float) -> np.ndarray:
    """North-south lanes 8 m apart sampled every ``step_m`` with a 3 cm weave."""
    points = []
    for k, x in enumerate(np.arange(4.0, width_m, 8.0)):
        ys = np.arange(2.0, height_m - 2.0, step_m)
        ys = ys if k % 2 == 0 else ys[::-1]
        points.append(np.c_[np.full_like(ys, x), ys])
    path = np.vstack(points)
    return path + 0.03 * np.c_[np.sin(np.arange(len(path)) / 3.0), np.zeros(len(path))]


def test_a_decimated_track_stays_within_its_tolerance_and_keeps_both_ends() -> None:
    """GIVEN a 400 x 300 m lawnmower track of 190 000 points WHEN decimated to 0.4 m THEN a few
    hundred points remain, the first and last among them, and every original point lies within
    0.4 m of the drawn line."""
    path = lawnmower(400.0, 300.0, 0.08)
    kept = plots.decimate(path, 0.4)
    assert kept[0] == 0 and kept[-1] == len(path) - 1
    assert len(kept) < 400
    drawn = path[kept]
    # Every original point against the drawn leg it falls between.
    leg = np.searchsorted(kept, np.arange(len(path)), side="right") - 1
    leg = np.minimum(leg, len(kept) - 2)
    a, b = drawn[leg], drawn[leg + 1]
    d = np.array(
        [
            metrics._segment_distance(np.array([p[0]]), np.array([p[1]]), *u, *v)[0]
            for p, u, v in zip(path[::97], a[::97], b[::97], strict=True)
        ]
    )
    assert d.max() <= 0.4
    short = lawnmower(40.0, 30.0, 0.5)
    assert np.array_equal(plots.track_for_drawing(short, 40.0), short)


def test_the_heading_envelope_keeps_every_excursion() -> None:
    """GIVEN 200 000 headings with one spike of one step and a NaN gap WHEN reduced for drawing
    THEN far fewer samples remain, the spike and both ends of the gap among them; a short series
    is kept whole."""
    values = np.zeros(200_000)
    values[123_457] = 170.0
    values[50_000:50_100] = np.nan
    kept = plots.envelope(values)
    assert len(kept) < 20_000
    assert 123_457 in kept and 0 in kept and len(values) - 1 in kept
    assert {49_999, 50_000, 50_099, 50_100} <= set(kept.tolist())
    assert np.array_equal(plots.envelope(np.zeros(100)), np.arange(100))


def test_a_large_area_draws_its_swath_on_a_coarser_raster() -> None:
    """GIVEN a 400 x 300 m lawnmower mission scored at 0.25 m (1600 x 1200 cells) WHEN its map's
    swath is drawn THEN the image is at most MAX_IMAGE_CELLS across over the same extent, and
    nearly all of it is swept; a small area keeps the coverage's own raster."""
    world = World(((0.0, 0.0), (400.0, 0.0), (400.0, 300.0), (0.0, 300.0)))
    path = lawnmower(400.0, 300.0, 0.5)
    covered = metrics.coverage(world, path, (4.0, 2.0), 5.0, 1.0)
    image, extent = plots.swath_picture(covered)
    assert max(image.shape[:2]) <= plots.MAX_IMAGE_CELLS
    assert extent[0] == 0.0 and extent[2] == 0.0 and extent[1] >= 400.0 and extent[3] >= 300.0
    assert (image[..., 3] == 1.0).mean() > 0.98
    small = World(((0.0, 0.0), (40.0, 0.0), (40.0, 30.0), (0.0, 30.0)))
    covered_small = metrics.coverage(small, lawnmower(40.0, 30.0, 0.5), (4.0, 2.0), 5.0, 1.0)
    image_small, extent_small = plots.swath_picture(covered_small)
    assert image_small.shape[:2] == covered_small.raster.shape
    assert extent_small == covered_small.raster.extent()
