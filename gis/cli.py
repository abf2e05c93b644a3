"""``auh-mission``: missions in world coordinates, in and out.

    auh-mission import AREA.geojson|SURVEY.plan|AREA.kml --swath M [--overlap F]
                [--origin LAT,LON] [--lane-heading DEG] [--utm] -o MISSION.toml
    auh-mission export RUN_DIR [--geojson F] [--plan F] [--kml F] [--gpx F] [--mcap F]
                [--origin LAT,LON]

Exit status: 0 done; 2 a bad input file or argument, with a message naming the file, the
feature and the problem, and nothing written; 1 an unexpected fault.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from gis.area import EXIT_OK, EXIT_USAGE, GisError, LonLat
from gis.output import write_atomically
from protocol.version import add_version_argument


def parse_origin(text: str) -> LonLat:
    """``LAT,LON`` in degrees as (lon, lat)."""
    parts = text.split(",")
    try:
        lat, lon = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected LAT,LON in degrees, e.g. 59.91,10.73; got {text!r}"
        ) from None
    if not (-90.0 <= lat <= 90.0 and -180.0 <= lon <= 180.0):
        raise argparse.ArgumentTypeError(f"LAT,LON outside [-90, 90] x [-180, 180]: {text!r}")
    return (lon, lat)


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="auh-mission",
        description="Survey areas from GeoJSON, QGC .plan or KML into B1's mission file, and "
        "runs out to GeoJSON, .plan, KML, GPX and MCAP.",
    )
    add_version_argument(parser)
    commands = parser.add_subparsers(dest="command", required=True)
    imp = commands.add_parser("import", help="an area in WGS84 to a mission file in local metres")
    imp.add_argument("area", type=Path, help="a .geojson/.json, .plan or .kml file")
    imp.add_argument("--swath", type=float, required=True, help="one-side swath w, metres")
    imp.add_argument("--overlap", type=float, default=0.2, help="eta (default 0.2)")
    imp.add_argument(
        "--origin",
        type=parse_origin,
        help="LAT,LON of the local frame's origin (default: the area's centroid)",
    )
    imp.add_argument("--lane-heading", type=float, help="lane direction, degrees from north")
    imp.add_argument("--utm", action="store_true", help="UTM instead of the local tangent plane")
    imp.add_argument("-o", "--out", type=Path, required=True, help="the mission file to write")
    exp = commands.add_parser("export", help="a run directory to GeoJSON, .plan, KML, GPX, MCAP")
    exp.add_argument("run_dir", type=Path, help="a run directory (auh-sil run --out DIR)")
    for kind in ("geojson", "plan", "kml", "gpx", "mcap"):
        exp.add_argument(f"--{kind}", type=Path, help=f"write the {kind} file here")
    exp.add_argument("--origin", type=parse_origin, help="LAT,LON for a run flown without a datum")
    return parser


def run_import(args: argparse.Namespace) -> int:
    from gis.importer import ImportOptions, import_area
    from gis.projection import format_error_m
    from gis.readers import read_area

    options = ImportOptions(
        swath_m=args.swath,
        overlap=args.overlap,
        origin=args.origin,
        lane_heading_deg=args.lane_heading,
        projection="utm" if args.utm else "ltp",
    )
    imported = import_area(read_area(args.area), options)
    write_atomically(args.out, imported.text)
    mission = imported.mission
    datum = mission.datum
    assert datum is not None
    zone = f" {datum.utm_zone}" if datum.utm_zone else ""
    print(
        f"wrote {args.out}: area {imported.area_m2:.0f} m^2, {imported.size_m:.0f} m across, "
        f"{len(mission.nogo)} no-go zone(s), start ({mission.spec.start_x_m:.1f}, "
        f"{mission.spec.start_y_m:.1f}) m"
    )
    print(
        f"datum: {datum.projection}{zone} at lat {datum.lat_deg:.7f}, lon {datum.lon_deg:.7f} "
        f"(WGS84); projection error over the area: {format_error_m(imported.projection_error_m)} m"
    )
    return EXIT_OK


def run_export(args: argparse.Namespace) -> int:
    from gis.exporters import export_run

    for line in export_run(args):
        print(line)
    return EXIT_OK


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    try:
        if args.command == "import":
            return run_import(args)
        return run_export(args)
    except GisError as exc:
        print(f"auh-mission: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


if __name__ == "__main__":
    raise SystemExit(main())
