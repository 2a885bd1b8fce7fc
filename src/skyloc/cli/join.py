"""``skyloc join --flight FLIGHT --ranges RANGES -o LOG.csv``: the range log a real flight gives.

FLIGHT is a PX4 ULog, an ArduPilot DataFlash log or a MAVLink telemetry log (detected from its
content); RANGES the ranging device's file (generic CSV or arduino-dw1000 serial output). The clock
offset between them is estimated from the data (``--clock-offset auto``) or given; every row gets
the drone position at its time and the bounds ``gamma_d``, ``gamma_h`` of that position's error.
``skyloc localize LOG.csv`` then needs no further option.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .common import JsonOpt
from .output import emit_json, report_written

__all__ = ["join_cmd", "register"]


def _parse_pair(text: str, what: str) -> tuple[float, float]:
    from ..exceptions import ParameterError

    try:
        h, v = (float(p) for p in text.split(","))
    except ValueError:
        raise ParameterError(f"{what} {text!r} is not H,V in metres, e.g. {what} 2.5,4.") from None
    if not (h > 0 and v > 0) or h != h or v != v:
        raise ParameterError(f"{what} {text!r}: both values must be positive metres.")
    return h, v


def join_cmd(
    flight: Annotated[Path, typer.Option("--flight", help="Flight log: PX4 .ulg, ArduPilot .bin or MAVLink .tlog.")],
    ranges: Annotated[Path, typer.Option("--ranges", help="Ranging file: CSV time,node,range[,fp_power][,rx_power]"
                                         "[,antenna] or arduino-dw1000 serial output.")],
    out: Annotated[Path, typer.Option("--out", "-o", help="The joined range log (CSV) to write.")],
    clock_offset: Annotated[str, typer.Option(
        "--clock-offset", help="'auto' (estimate from the data) or SECONDS (flight clock - ranging clock).")] = "auto",
    sigma_factor: Annotated[float, typer.Option(
        "--sigma-factor", help="Bound = this x the autopilot's 1-sigma position accuracy.")] = 3.0,
    nlos_db: Annotated[float, typer.Option(
        "--nlos-db", help="Leave out rows with rx_power - fp_power above this (dB; APS006: > 10 dB is NLOS).")] = 10.0,
    keep_nlos: Annotated[bool, typer.Option("--keep-nlos", help="Keep the rows --nlos-db would leave out.")] = False,
    accuracy: Annotated[str | None, typer.Option(
        "--accuracy", help="H,V 1-sigma metres for flight logs that give no position accuracy.")] = None,
    nodes: Annotated[str | None, typer.Option(
        "--nodes", help="Comma-separated ids of the deployed nodes: rows of any other node are bad rows.")] = None,
    origin: Annotated[str | None, typer.Option(
        "--origin", help="LAT,LON[,ALT_AMSL] of the local frame (default: the take-off point), e.g. to share "
                         "one frame across sorties.")] = None,
    plan_file: Annotated[Path | None, typer.Option(
        "--plan", help="The plan flown: report the waypoints missed (holes) and how to re-fly them; the joined "
                       "log is then in the plan's frame.")] = None,
    refly_out: Annotated[Path | None, typer.Option(
        "--refly-out", help="With --plan: write the plan of the missed waypoints (JSON) to fly them again.")] = None,
    skip_bad_rows: Annotated[bool, typer.Option(
        "--skip-bad-rows", help="Leave out unusable rows (reported) instead of stopping.")] = False,
    json_: JsonOpt = False,
) -> None:
    """Join a flight log and a ranging file into the range log `skyloc localize` reads."""
    from .._io import check_writable
    from ..exceptions import InputFileError, ParameterError
    from ..flightlog import read_flight_log
    from ..flightlog.ranges import read_ranges
    from ..localize.join import ClockOffset, estimate_clock_offset, join_ranges, write_joined_log

    check_writable(out, "--out", (".csv",))
    if not (0 < sigma_factor <= 100):  # also nan
        raise ParameterError(f"--sigma-factor {sigma_factor:g} must be in (0, 100] (3: a 3-sigma bound).")
    if not (-100 <= nlos_db <= 100):
        raise ParameterError(f"--nlos-db {nlos_db:g} must be a difference in dB within [-100, 100] (10 per APS006).")
    frame, plan = None, None
    if refly_out is not None:
        if plan_file is None:
            raise ParameterError("--refly-out needs --plan PLAN.json (the plan whose missed waypoints to re-fly).")
        check_writable(refly_out, "--refly-out", (".json",))
    if plan_file is not None:
        from ..planning.plan import Plan
        from .export import resolve_frame

        plan = Plan.load(plan_file)
        frame = resolve_frame(plan, origin, None)  # the comparison needs one frame: the plan's
    elif origin is not None:
        from ..field.geodesy import LocalFrame

        frame = LocalFrame.parse(origin, 90.0)
    acc = _parse_pair(accuracy, "--accuracy") if accuracy else None
    track = read_flight_log(flight, frame)
    rs = read_ranges(ranges)
    if rs.n_bad and not skip_bad_rows:
        shown = "; ".join(f"line {b.line}: {b.reason}" for b in rs.bad_rows[:3])
        raise InputFileError(f"{ranges}: {rs.n_bad} bad row{'s' if rs.n_bad != 1 else ''} ({shown}); fix them or "
                             "pass --skip-bad-rows to leave them out.")
    if clock_offset.strip().lower() == "auto":
        clock = estimate_clock_offset(track, rs)
    else:
        try:
            tau = float(clock_offset)
        except ValueError:
            raise ParameterError(
                f"--clock-offset {clock_offset!r} is neither 'auto' nor a number of seconds.") from None
        if tau != tau or abs(tau) == float("inf"):
            raise ParameterError("--clock-offset must be a finite number of seconds.")
        clock = ClockOffset(offset_s=tau, uncertainty_s=0.0, method="given")
    node_set = {n.strip() for n in nodes.split(",") if n.strip()} if nodes else None
    res = join_ranges(track, rs, clock, sigma_factor=sigma_factor, nlos_db=None if keep_nlos else nlos_db,
                      nodes=node_set, accuracy=acc)
    if res.bad_rows and not skip_bad_rows:
        n = len(res.bad_rows)
        shown = "; ".join(f"line {ln}: {why}" for ln, why in res.bad_rows[:3])
        raise InputFileError(f"{ranges}: {n} row{'s' if n != 1 else ''} cannot be joined ({shown}); pass "
                             "--skip-bad-rows to leave them out.")
    if not res.counts["rows_written"]:
        raise InputFileError(f"no range of {ranges} falls within the flight log at clock offset "
                             f"{clock.offset_s:+.3f} s: nothing to write.")
    written = [write_joined_log(out, res, rs.node_names)]
    c = res.columns
    flown = None
    if plan is not None:
        import numpy as np

        from ..localize.flown import approximate_nodes, flown_vs_plan, refly_plan

        approx = approximate_nodes(c, len(rs.node_names))
        flown = flown_vs_plan(plan, track, np.column_stack([c["x"], c["y"]]),
                              nodes={name: approx[k] for k, name in enumerate(rs.node_names)})
        if refly_out is not None and flown["missed"]:
            from .output import write_json

            written.append(write_json(refly_out, refly_plan(plan, flown["missed_index"]).to_dict()))
    doc = {"flight": track.summary(), "ranges": {"file": str(ranges), "format": rs.fmt, "rows": len(rs) + rs.n_bad,
                                                 "bad_rows": rs.n_bad + len(res.bad_rows),
                                                 "ignored_lines": rs.ignored_lines, "nodes": len(rs.node_names)},
           **clock.to_dict(), "counts": res.counts, "out": str(out), "flown_vs_plan": flown,
           "gamma_d_m": {"min": float(c["gamma_d"].min()), "max": float(c["gamma_d"].max())},
           "gamma_h_m": {"min": float(c["gamma_h"].min()), "max": float(c["gamma_h"].max())},
           "bad_rows": [{"line": ln, "reason": why} for ln, why in res.bad_rows[:1000]] +
                       [b.to_dict() for b in rs.bad_rows[:1000]]}
    if json_:
        emit_json(doc)
        return
    report_written(written)
    typer.echo(f"clock offset {clock.offset_s:+.3f} s +- {clock.uncertainty_s:.3f} s ({clock.method}"
               + (f", drift {clock.drift * 1e6:+.1f} ppm" if clock.drift else "") + "); "
               f"{res.counts['rows_written']:,} of {len(rs):,} ranges joined to {track.fmt} ({track.source}); "
               f"gamma_d {c['gamma_d'].min():.2f}-{c['gamma_d'].max():.2f} m, "
               f"gamma_h {c['gamma_h'].min():.2f}-{c['gamma_h'].max():.2f} m.")
    if flown is not None:
        typer.echo(f"plan: {flown['waypoints']} waypoints, {flown['flown']} flown ({flown['silent']} without a range "
                   f"near), {flown['missed']} missed in {len(flown['holes'])} hole(s), "
                   f"{len(flown['nodes_at_risk'])} node(s) near them"
                   + ("" if flown["guarantee_kept"] else
                   f"; the plan's guarantee does not hold there: re-fly them ({flown['refly_length_m']:.0f} m, "
                   "--refly-out)") + ".")
    left = {k: v for k, v in res.counts.items() if k not in ("ranges_read", "rows_written") and v}
    if left:
        typer.echo("left out: " + ", ".join(f"{k.replace('_', ' ')} {v:,}" for k, v in left.items()))


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``skyloc join``."""
    app.command("join")(join_cmd)
