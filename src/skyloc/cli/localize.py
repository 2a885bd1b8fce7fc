"""``skyloc localize LOG.csv``: certified positions from a real (or simulated) range log.

Per node: the least-squares position of Eq. (3.8), its certified error bound (the farthest point
of the region the error model of Sec. 3.2 allows, robust to one undetected NLOS outlier), the
Eq. (3.9) triple beside it, the outliers found and the flags; ``--secure`` adds the ch. 5 verdict
and reports an accepted node at the centre it certifies. The error model's defaults are the
field's (:data:`skyloc.secure.threat.FIELD`): a drone within 1 m / 1 m of its logged position,
antennas up to 2 m above the ground; ``--json`` prints them as ``assumptions``.
Bad rows are listed (line and reason) and stop the command with exit 2 unless --skip-bad-rows.
Exit codes: 0 when at least one node is localized, 2 when none is (the outputs are still
written, one line on stderr says so) or on a user mistake.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer

from ..planning.params import DEM, DEM_ACCURACY, EPS_S, GAMMA_D, GAMMA_H
from .common import JsonOpt, option
from .output import emit_json, err_console, print_table, progress_line, report_written, settings

__all__ = ["localize_cmd", "register", "write_positions_csv"]

#: Columns of ``-o positions.csv`` (what ``skyloc view --positions`` reads). With --secure, ``position``
#: says whether x, y is the certified centre of an accepted node (``secure_centre``) or the least squares,
#: and ``secure_bound_m`` is the verdict's bound.
POSITION_COLUMNS = ("node", "x", "y", "bound_m", "ranges", "ranges_used", "outliers", "reason", "flags",
                    "residual_rms_m", "beta_min_deg", "triple_d_min_m", "eq39_m", "triple_lines", "position",
                    "secure_bound_m")


def write_positions_csv(path: Path, nodes: list[dict]) -> Path:
    """Write the per-node results as CSV (:data:`POSITION_COLUMNS`), atomically."""
    import csv

    from .._io import atomic_output

    def fmt(v):
        return "" if v is None else (f"{v:.6f}" if isinstance(v, float) else str(v))

    with atomic_output(path, "w") as fh:
        w = csv.writer(fh, lineterminator="\n")
        w.writerow(POSITION_COLUMNS)
        for d in nodes:
            t = d.get("triple") or {}
            w.writerow([d["node"], fmt(d["x"]), fmt(d["y"]), fmt(d["bound_m"]), d["ranges"], d["ranges_used"],
                        d["outliers"], d["reason"], " ".join(d["flags"]), fmt(d["residual_rms_m"]),
                        fmt(t.get("beta_min_deg")), fmt(t.get("d_min_m")), fmt(t.get("eq39_m")),
                        " ".join(map(str, t.get("lines", []))) or "", d.get("position", ""),
                        fmt((d.get("secure") or {}).get("bound_m"))])
    return Path(path)


def _say(text: str, out: bool) -> None:
    if out:
        typer.echo(text)
    else:
        err_console.print(text, highlight=False, markup=False)


def _list_bad_rows(bad, n_bad: int, limit: int = 20, out: bool = False) -> None:
    for b in bad[:limit]:
        _say(f"  line {b.line}: {b.reason}", out)
    if n_bad > limit:
        _say(f"  ... and {n_bad - limit} more (all of them with --json)", out)


MODEL_HELP = (
    "The certified bound holds whenever every direct range errs by at most --eps-s, the drone is within "
    "--gamma-d (horizontally) and --gamma-h (vertically) of its logged position (a row's gamma_d / gamma_h "
    "columns replace them for that row), every antenna is between the ground and --node-height-max, "
    "non-line-of-sight only lengthens a range and at most one of a node's certifying ranges is an undetected "
    "outlier. The defaults are the field model of the secure commands (a GPS drone, sensors on stakes). "
    "Without --dem the ground is flat at the take-off altitude; with --dem each node's ground is the DEM's "
    "(within --dem-accuracy) over where its bound says it is.")


def localize_cmd(
    log: Annotated[list[Path], typer.Argument(
        help="Range log CSV(s): time,node,x,y,z,range[,orientation][,quality][,gamma_d][,gamma_h]; several "
             "logs (one per sortie or drone) are localized together.")],
    eps_s: option(EPS_S) = 0.10,
    gamma_d: option(GAMMA_D, help="Rolling (GPS) precision gamma_d (m): the drone is within it horizontally of "
                                  "its logged position (field model: 1; RTK: ~0.05).") = 1.0,
    gamma_h: option(GAMMA_H, help="Altitude precision gamma_h (m): the drone is within it vertically of its "
                                  "logged altitude (field model: 1).") = 1.0,
    precision: Annotated[float | None, typer.Option(
        "--precision", help="Required precision eps_L (m): flag bounds above it and ranges below its d_min.")] = None,
    secure: Annotated[bool, typer.Option(
        "--secure", help="Add the verifiable-multilateration verdict of ch. 5 (distance-bounded ranges).")] = False,
    error_bound: Annotated[float | None, typer.Option(
        "--error-bound", max=1e4,
        help="--secure: displacement (m) tolerated on an accepted position; default 5 (field model), 1 when "
             "every drone error, antenna height and --distance-reduction is 0.")] = None,
    node_height_max: Annotated[float, typer.Option(
        "--node-height-max", "--z-max", max=1e3,
        help="A node's antenna may be anywhere from the ground to this height (m): it widens every bound "
             "(0: antennas on the ground); also --secure's z_max.")] = 2.0,
    distance_reduction: Annotated[float, typer.Option(
        "--distance-reduction", "--delta-r", max=1e3,
        help="--secure: how much a PHY-level attack may shorten a distance-bounded range (m).")] = 0.30,
    skip_bad_rows: Annotated[bool, typer.Option(
        "--skip-bad-rows", help="Leave out unusable rows (reported) instead of stopping.")] = False,
    origin: Annotated[str | None, typer.Option(
        "--origin", help="LAT,LON[,ALT_AMSL] (deg, m) of the local frame of a WGS84 (lat,lon,alt) log.")] = None,
    heading: Annotated[float, typer.Option(
        "--heading", help="Compass bearing (deg clockwise from north) of the local x axis, with --origin.")] = 90.0,
    dem: option(DEM, help="Ground elevation model (GeoTIFF, any CRS): each node's ground from it (iterated), "
                          "the origin being the take-off, the datum of the log's z.") = None,
    dem_accuracy: option(DEM_ACCURACY) = None,
    out: Annotated[Path | None, typer.Option("--out", "-o", help="Write the positions as CSV.")] = None,
    json_: JsonOpt = False,
) -> None:
    """Localize every node of a range log with a certified error bound (Eqs. 3.6-3.9, ch. 5)."""
    from .._io import check_writable
    from ..exceptions import InputFileError, NoResultError
    from ..localize import LocalizeOptions, localize_log
    from ..planning.params import HEADING

    HEADING.check(heading)
    opts = LocalizeOptions(eps_s=eps_s, gamma_d=gamma_d, gamma_h=gamma_h, precision=precision, secure=secure,
                           error_bound=error_bound, node_height_max=node_height_max,
                           distance_reduction=distance_reduction)
    if out is not None:
        check_writable(out, "--out", (".csv",))
    if dem_accuracy is not None and dem is None:
        from ..exceptions import ParameterError

        raise ParameterError("--dem-accuracy is the accuracy of a --dem: give the DEM too, or drop it.")
    frame = None
    if origin is not None:
        from ..field.geodesy import LocalFrame

        frame = LocalFrame.parse(origin, heading)
    logs, where = list(log), log[0] if len(log) == 1 else Path(", ".join(map(str, log)))
    quiet = json_ or settings.quiet
    t0 = time.monotonic()
    last = [t0]

    def say(msg: str) -> None:
        now = time.monotonic()
        if not quiet and now - last[0] >= settings.every:
            last[0] = now
            progress_line(f"{msg} ({now - t0:.0f} s)")

    try:
        if dem is None:
            res = localize_log(logs, opts, skip_bad_rows=skip_bad_rows, progress=say, frame=frame)
        else:  # over relief: the height iteration (skyloc.localize.terrain)
            from ..localize.terrain import localize_log_on_dem

            res = localize_log_on_dem(logs, Path(dem), opts, dem_accuracy=dem_accuracy, frame=frame,
                                      skip_bad_rows=skip_bad_rows, progress=say)
    except InputFileError as exc:
        bad = getattr(exc, "bad_rows", None)   # attached by the reader that refused the rows
        if bad is not None:
            n_bad: int = getattr(exc, "n_bad", len(bad))
            if json_:
                emit_json({"nodes": [], "bad_rows": [b.to_dict() for b in bad], "bad_rows_total": n_bad,
                           "error": str(exc)})
            else:
                # the list is the report (stdout); the refusal is one line (stderr)
                typer.echo(f"{n_bad} bad row{'s' if n_bad != 1 else ''} in {where}:")
                _list_bad_rows(bad, n_bad, out=True)
        raise
    doc = res.to_dict()
    s = doc["summary"]
    none = NoResultError(_nothing_localized(res.nodes, where)) if not s["localized"] else None
    if out is not None:
        report_written([write_positions_csv(out, res.nodes)])
    if json_:
        emit_json(doc)
        if none is not None:
            raise none
        return
    if res.n_bad:
        err_console.print(f"skipped {res.n_bad} bad row{'s' if res.n_bad != 1 else ''}:", highlight=False)
        _list_bad_rows(res.bad_rows, res.n_bad)
    rows = []
    for d in res.nodes[:50]:
        rows.append((d["node"], "-" if d["x"] is None else f"{d['x']:.3f}", "-" if d["y"] is None else f"{d['y']:.3f}",
                     "-" if d["bound_m"] is None else f"{d['bound_m']:.3f}", d["ranges_used"], d["outliers"],
                     d["reason"], ", ".join(d["flags"])))
    model = doc["assumptions"]["error_model"]
    print_table(f"{where}: certified positions ({model} error model: eps_s = {eps_s:g} m, gamma_d = {gamma_d:g} m, "
                f"gamma_h = {gamma_h:g} m, antennas 0-{node_height_max:g} m"
                + (f"; --secure: accepted nodes at their certified centre, error bound "
                   f"{opts.secure_error_bound:g} m" if secure else "") + ")",
                ["node", "x (m)", "y (m)", "bound (m)", "ranges used", "outliers", "reason", "flags"], rows)
    if len(res.nodes) > 50:
        typer.echo(f"... {len(res.nodes) - 50} more nodes (use --json or -o).")
    worst = "n/a" if s["worst_bound_m"] is None else f"{s['worst_bound_m']:.3f} m"
    typer.echo(f"{s['localized']}/{s['nodes']} nodes localized, worst certified bound {worst}, "
               f"{s['outliers']} outlier ranges left out, {s['flagged']} nodes flagged, "
               f"{s['bounds_rechecked']} bounds re-checked independently.")
    t = doc["terrain"]
    typer.echo(f"terrain: {t}." if isinstance(t, str) else
               f"terrain: {t['terrain']}; {t['rounds']} rounds of the height iteration "
               f"({'converged' if t['converged'] else 'NOT converged: the bounds hold, they are not the tightest'}).")
    if secure:
        typer.echo(f"--secure: {s['secure_accepted']} of {s['localized']} localized nodes accepted (error bound "
                   f"{opts.secure_error_bound:g} m); accepted nodes are printed at the centre their verdict certifies.")
    if none is not None:
        raise none


def _nothing_localized(nodes: list[dict], log: Path) -> str:
    """The one line of a run that localized no node: how many nodes, the commonest reasons, a way out."""
    from collections import Counter

    why = Counter(d["reason"] for d in nodes).most_common(2)
    listed = ", ".join(f"{k} {v}" for k, v in why)
    return (f"{log}: no node could be localized ({len(nodes)} node{'s' if len(nodes) != 1 else ''}: {listed}); "
            "see the reasons above or in --json (an inconsistent node may need larger --eps-s, --gamma-d, "
            "--gamma-h or --node-height-max).")


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``skyloc localize``."""
    app.command("localize", help=(localize_cmd.__doc__ or "").strip() + " " + MODEL_HELP
                + " Exit 0 when at least one node is localized, 2 when none is.")(localize_cmd)
