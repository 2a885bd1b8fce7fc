"""Time of ``skyloc join`` against the time to read its two inputs (issue 25's closing note).

A one-hour 10 Hz flight (a lawnmower over 1000 x 900 m at 5 m/s, GPS error) written as a MAVLink
telemetry log and a DataFlash log, and N ranges to 400 nodes on a clock 3.7 s behind::

    python benchmarks/bench_join.py 10000000     # the issue's size (~430 MB of CSV; ~5 min here)
    python benchmarks/bench_join.py              # 10^6 ranges (under 2 minutes on this machine)

Prints, for the tlog and the .bin: reading the flight log (pymavlink), reading the ranging CSV
(our reader, and pyarrow's CSV parser alone for reference), the clock estimate, the join, the
write, and the ratio of the join's own work (estimate + join + write) to the two reads.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np


def ranges_csv(path: Path, flight, n: int, offset: float, seed: int = 0, chunk: int = 1_000_000) -> None:
    import pyarrow as pa
    import pyarrow.csv as pacsv

    rng = np.random.default_rng(seed)
    nodes = rng.uniform([0, 0], [1000, 900], (400, 2))
    t = np.sort(rng.uniform(flight.t[0], flight.t[-1], n))
    with open(path, "wb") as fh:
        fh.write(b"time,node,range,fp_power,rx_power\n")
        for lo in range(0, n, chunk):
            tf = t[lo:lo + chunk]
            k = rng.integers(0, len(nodes), len(tf))
            p = np.column_stack([np.interp(tf, flight.t, flight.actual[:, i]) for i in range(3)])
            s = np.sqrt(((p[:, :2] - nodes[k]) ** 2).sum(1) + p[:, 2] ** 2) + rng.uniform(-0.1, 0.1, len(tf))
            rx = -80.0 - 0.01 * s
            tab = pa.table({"time": np.round(tf - offset, 4), "node": pa.array([f"n{i}" for i in k]),
                            "range": np.round(s, 4), "fp_power": np.round(rx - 2.0, 2), "rx_power": np.round(rx, 2)})
            pacsv.write_csv(tab, fh, pacsv.WriteOptions(include_header=False, quoting_style="none"))


def main(n: int) -> None:
    import pyarrow.csv as pacsv

    from skyloc.flightlog import read_flight_log
    from skyloc.flightlog.ranges import read_ranges
    from skyloc.flightlog.simulate import fly, write_dataflash, write_tlog
    from skyloc.localize.join import estimate_clock_offset, join_ranges, write_joined_log

    wps = []
    for i, x in enumerate(np.arange(0, 1001, 50.0)):
        wps += [(x, 0.0), (x, 900.0)] if i % 2 == 0 else [(x, 900.0), (x, 0.0)]
    flight = fly(wps, 20.0, speed=5.0, hold=1.0, rate=10.0, seed=1)
    keep = flight.t <= flight.t[0] + 3600.0
    for a in ("t", "actual", "logged", "yaw"):
        setattr(flight, a, getattr(flight, a)[keep])
    d = Path(tempfile.mkdtemp(prefix="bench_join_"))
    t0 = time.perf_counter()
    ranges_csv(d / "ranges.csv", flight, n, 3.7)
    print(f"flight {flight.t[-1] - flight.t[0]:.0f} s at 10 Hz ({len(flight.t)} samples); {n:,} ranges "
          f"({(d / 'ranges.csv').stat().st_size / 1e6:.0f} MB, written in {time.perf_counter() - t0:.1f} s)")
    write_tlog(d / "f.tlog", flight)
    write_dataflash(d / "f.bin", flight)
    t = time.perf_counter()
    pacsv.read_csv(d / "ranges.csv")
    t_arrow = time.perf_counter() - t
    t = time.perf_counter()
    rs = read_ranges(d / "ranges.csv")
    t_ranges = time.perf_counter() - t
    for name in ("f.tlog", "f.bin"):
        t = time.perf_counter()
        tr = read_flight_log(d / name)
        t_flight = time.perf_counter() - t
        t = time.perf_counter()
        c = estimate_clock_offset(tr, rs)
        t_clock = time.perf_counter() - t
        t = time.perf_counter()
        res = join_ranges(tr, rs, c)
        t_join = time.perf_counter() - t
        t = time.perf_counter()
        write_joined_log(d / f"{name}.joined.csv", res, rs.node_names)
        t_write = time.perf_counter() - t
        reads = t_flight + t_ranges
        own = t_clock + t_join + t_write
        print(f"{name}: read flight {t_flight:.2f} s, read ranges {t_ranges:.2f} s (pyarrow alone {t_arrow:.2f} s); "
              f"clock {t_clock:.2f} s (offset {c.offset_s:+.3f} +- {c.uncertainty_s:.3f} s, true +3.700), "
              f"join {t_join:.2f} s, write {t_write:.2f} s ({res.counts['rows_written']:,} rows); "
              f"join's own work / the two reads = {own / reads:.2f}")


if __name__ == "__main__":
    main(int(float(sys.argv[1])) if len(sys.argv) > 1 else 1_000_000)
