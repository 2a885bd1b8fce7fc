"""Real range logs in, certified positions out (ch. 3 error model, Eq. 3.8, ch. 5 verdict).

* :mod:`.rangelog` -- the CSV format, a chunked reader listing every bad row, an atomic writer;
* :mod:`.certify` -- the exact annulus of one range and the certified region / bound of a node;
* :mod:`.outliers` -- the certifying ranges and the non-line-of-sight outliers the bound proves;
* :mod:`.solve` -- per-node localization of a log (batched, streamed) and its slow oracle;
* :mod:`.simlog` -- range logs of simulated missions (``--log-out``, the closed-loop tests).
"""

from .rangelog import (
    BadRow,
    RangeLog,
    RangeLogReader,
    find_duplicates,
    read_range_log,
    write_range_log,
)
from .simlog import record_to_log_arrays, simulate_log, write_example
from .solve import (
    LocalizeOptions,
    LocalizeResult,
    check_bounds,
    localize_log,
    localize_records,
    localize_reference,
)

__all__ = ["BadRow", "LocalizeOptions", "LocalizeResult", "RangeLog", "RangeLogReader", "check_bounds",
           "find_duplicates", "localize_log", "localize_records", "localize_reference", "read_range_log",
           "record_to_log_arrays", "simulate_log", "write_example", "write_range_log"]
