"""Every bad input is one line and exit code 2: cases generated from the CLI's own option definitions.

For every command of ``skyloc`` (walked from the typer app, so a new command is covered without
editing this file):

* each numeric option x {negative, zero, NaN, inf, huge, non-number}: NaN, inf and non-numbers
  must be refused (exit 2); the other values either run (exit 0, within seconds: the work guards
  refuse what would not) or are refused; never a traceback, never another exit code;
* each input-file option x {missing, empty, binary, truncated, wrong type, directory}: exit 2;
* each output-file option x {missing folder, a folder, /dev/full}: exit 2 and nothing changed;
* each plan-file input x the plan schema's faults (:data:`PLAN_FAULTS`: a missing, negative or
  ill-typed parameter, waypoints of the wrong type, NaN, a newer version, a foreign format):
  exit 2, one line naming the field (docs/plan-format.md);

and a refusal is exactly one line on stderr, after any progress lines (which the cases print at every
step, as the slowest machine would: ``settings.every = 0``), and a refused NaN/inf/non-number comes
before any progress. No case depends on the machine's speed: the fixtures run without any time
limit, and the per-case guard against a hang (:data:`CASE_SECONDS`) is far above an honest run even
on one loaded core with cold numba caches. Options shared through one code path (the scenario,
campaign and output options of the commands generated from the planner registry) are exercised on
one planner; each planner's own options on every planner. Hypothesis fuzzes the parsers.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.main import get_command

from skyloc.cli.main import app, main

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"
NUMERIC_VALUES = {"negative": "-1", "zero": "0", "nan": "nan", "inf": "inf", "huge": "1e300", "non-number": "abc"}
MUST_REFUSE = {"nan", "inf", "non-number"}
INPUT_NAMES = {"plan_file", "log", "nodes_file", "results", "positions", "field", "flight", "ranges"}
OUTPUT_NAMES = {"out", "plot", "export", "log_out"}
FOLDER_OUTPUTS = {("reproduce", "out"), ("demo", "out")}
#: Options of the registry-generated commands that the same code handles for every planner.
SHARED = {"area", "h", "r", "eps_s", "gamma_d", "gamma_h", "nodes", "missions", "seed", "deployment", "cell",
          "nodes_file", "out", "plot", "export", "log_out", "origin", "heading", "json_", "require_battery",
          "scan_direction", "field", "recover", "alias_retry", "battery_m", "drones", "home"}
#: The threat-model and plan options of ``skyloc secure``: one definition, one parser (``_model``) for
#: every secure command, exercised on the first command that has them.
SECURE_SHARED = {"threat", "eps_s", "node_height_max", "gamma_d", "gamma_h", "distance_reduction", "error_bound",
                 "honest_nodes", "seed", "tsp", "altitude", "range_", "area", "out", "plot", "nodes", "nodes_file",
                 "battery_m", "drones"}
SECURE_SHARED |= {"h", "r"}  # the names of the options generated from their Params (issue 22)
#: A hang guard only: an honest case takes seconds, a cold numba compile on a loaded core a few minutes.
CASE_SECONDS = 1200
#: Faults of a valid plan file: label -> (JSON path in an OMNI plan, in a bee plan, new value or _DROP, the
#: field the one line must name).
_DROP = object()
PLAN_FAULTS = {
    "missing parameter": ("params.i_w", "params.r", _DROP, None),
    "negative parameter": ("params.r", "params.r", -100, None),
    "ill-typed parameter": ("params.eps_s", "guarantee.l_max", "0.1", None),
    "ill-typed guarantee": ("guarantee.precision", "guarantee.l_max", [1], None),
    "waypoints of strings": ("waypoints", "waypoints", [["a", "b"]], None),
    "waypoints ragged": ("waypoints", "waypoints", [[0, 1, 2]], None),
    "waypoints not a list": ("waypoints", "waypoints", {"x": 0}, None),
    "scan not one per waypoint": ("scan", "scan", [0], None),
    "nan altitude": ("altitude", "altitude", float("nan"), None),
    "nan waypoint": ("waypoints", "waypoints", [[float("nan"), 0.0]], None),
    "triangles out of range": ("params.area", "params.triangles", [[0, 1, 10**6]], None),
    "newer version": ("version", "version", 99, "version 99"),
    "foreign format": ("format", "format", "qgc-plan", "'format'"),
    "not an object": ("", "", [1, 2, 3], "top level"),
}


def _walk(cmd, path=()):
    if hasattr(cmd, "commands"):  # through list/get_command: the groups load their modules lazily
        for name in cmd.list_commands(None):
            yield from _walk(cmd.get_command(None, name), (*path, name))
    else:
        yield path, cmd


COMMANDS = dict(_walk(get_command(app)))


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """Valid inputs the commands need: plans, a range log, simulation results, a deployment."""
    d = tmp_path_factory.mktemp("inputs")
    for args in (["plan", "omni", "--area", "200x150", "--out", str(d / "omni.json")],
                 ["secure", "plan", "localizer-bee", "--area", "300x300", "--honest-nodes", "10",
                  "--out", str(d / "bee.json")],
                 ["simulate", "dir", "--area", "200x150", "--nodes", "5", "--missions", "1",
                  "--out", str(d / "sim.json")]):
        assert _run(args, guard=False)[0] == 0, args
    (d / "nodes.csv").write_text("x,y\n10,10\n100,80\n")
    from skyloc.flightlog.simulate import write_raw_logs  # a flight's raw logs for `join`
    write_raw_logs(d / "raw", [(0, 0), (60, 0), (60, 20), (0, 20), (0, 40), (60, 40)], 10.0,
                   [(20, 10), (40, 30), (10, 35)], 50.0, clock_offset=2.0)
    return {"flight": d / "raw" / "flight.tlog", "ranges": d / "raw" / "ranges.csv", "plan": d / "omni.json",
            "bee": d / "bee.json", "sim": d / "sim.json", "nodes": d / "nodes.csv",
            "log": EXAMPLES / "range_log.csv", "field": EXAMPLES / "field.geojson", "dir": d}


def _base(path: tuple, f: dict) -> list[str]:
    """Arguments that make ``path`` a small valid run (the case then changes one option)."""
    tmp = f["dir"]
    head = path[0]
    if path == ("plan", "auto"):  # a small search, a short check
        return ["--area", "200x150", "--search-seconds", "0.5", "--verify", "1", "--verify-nodes", "10"]
    if head == "plan" and path[1] in ("localizer-bee", "verifier-bee", "precise-verifier-bee") or head == "secure" \
            and path[1] == "plan":
        return ["--area", "300x300", "--honest-nodes", "10"] + (["--nodes", "4"] if "verifier" in path[-1] else [])
    if head == "plan":
        return ["--area", "200x150"]
    if head == "simulate":
        return ["--area", "200x150", "--nodes", "5", "--missions", "1"]
    return {
        ("compare",): ["omni", "dir", "--area", "200x150", "--nodes", "5", "--missions", "1"],
        ("plot",): [str(f["plan"]), "--out", str(tmp / "p.png")],
        ("connectivity",): ["--nodes", "300"],
        ("reproduce",): ["fig3.9", "--quick", "--out", str(tmp / "r")],
        ("demo",): ["--out", str(tmp / "demo")],
        ("export",): [str(f["plan"]), "--origin", "43.05,12.42", "-o", str(tmp / "m.plan")],
        ("localize",): [str(f["log"])],
        ("join",): ["--flight", str(f["flight"]), "--ranges", str(f["ranges"]), "-o", str(tmp / "j.csv")],
        ("view",): [str(f["plan"]), "-o", str(tmp / "v.html")],
        ("secure", "attack"): ["--attacks", "20", "--honest-nodes", "20", "--area", "300x300"],
        ("secure", "tsp"): ["--points", "8"],
        ("secure", "check"): [str(f["bee"])],
        ("precision",): [],
        ("antenna", "table"): [],
    }.get(path, [])


class _Hung(BaseException):
    """Not an Exception: the CLI must not turn the guard into an 'internal error' line."""


def _alarm(*_):
    raise _Hung(f"a case ran longer than {CASE_SECONDS} s: a hang, or work the guards should have refused")


class _Progress:
    """Records the progress lines (``skyloc.cli.output.progress_line``) and passes them to stderr."""

    def __init__(self, err):
        self.err, self.lines = err, []

    def write(self, text: str) -> None:
        self.lines.append(text.strip())
        self.err.write(text)

    def flush(self) -> None:
        pass


#: The progress lines of the last :func:`_run` (see :func:`_one_line`).
LAST_PROGRESS: list[str] = []


def _run(argv: list[str], guard: bool = True) -> tuple[int, str, str]:
    """Run the real entry point in-process; (exit code, stdout, stderr).

    Numerical warnings (overflow, invalid value) are written to stderr as Python would print them
    to a user's terminal: a value that overflows the arithmetic is a silently wrong answer.
    Progress lines are printed at every step (``settings.every = 0``) and recorded in
    :data:`LAST_PROGRESS`. ``guard`` arms the hang guard (not around fixture set-up).
    """
    import contextlib
    import io
    import warnings

    from skyloc.cli.output import settings

    out, err = io.StringIO(), io.StringIO()
    rec = _Progress(err)
    LAST_PROGRESS[:] = []
    saved = settings.every, settings.progress_to, settings.quiet
    settings.every, settings.progress_to, settings.quiet = 0.0, rec, False
    old = signal.signal(signal.SIGALRM, _alarm) if guard else None
    if guard:
        signal.alarm(CASE_SECONDS)
    try:
        # the CLI's consoles write to whatever sys.stdout / sys.stderr are when they print
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", RuntimeWarning)
            try:
                main(argv)
                code = 0
            except SystemExit as exc:
                code = exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 1)
        for w in caught:
            if issubclass(w.category, RuntimeWarning):
                err.write(f"{w.filename}:{w.lineno}: RuntimeWarning: {w.message}\n")
    finally:
        if guard:
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old)
        settings.every, settings.progress_to, settings.quiet = saved
        LAST_PROGRESS[:] = rec.lines
    return code, out.getvalue(), err.getvalue()


def _option_cases():
    seen_shared = set()
    seen_callbacks = set()
    for path, cmd in COMMANDS.items():
        fn = getattr(cmd.callback, "__wrapped__", cmd.callback)
        if id(fn) in seen_callbacks:  # an alias (plan localizer-bee = secure plan localizer-bee)
            continue
        seen_callbacks.add(id(fn))
        generated = path[0] in ("plan", "simulate") and len(path) == 2 and not fn.__module__.endswith("cli.secure")
        for p in cmd.params:
            if getattr(p, "is_flag", False) or not p.opts or not p.opts[0].startswith("-"):
                continue
            kind = str(p.bare_type())
            if (generated and p.name in SHARED) or (fn.__module__.endswith("cli.secure") and p.name in SECURE_SHARED):
                key = (path[0] if generated else "secure", p.name)
                if key in seen_shared:
                    continue
                seen_shared.add(key)
            if kind in ("int", "float", "list[float]"):
                for label in NUMERIC_VALUES:
                    yield pytest.param(path, p.opts[0], "numeric", label, id=f"{' '.join(path)} {p.opts[0]} {label}")
            elif p.name in INPUT_NAMES:
                for label in ("missing", "empty", "binary", "truncated", "wrong type", "directory"):
                    yield pytest.param(path, p.opts[0], "input", label, id=f"{' '.join(path)} {p.opts[0]} {label}")
            elif p.name in OUTPUT_NAMES and (path[0], p.name) not in FOLDER_OUTPUTS:
                for label in ("missing folder", "directory", "/dev/full"):
                    yield pytest.param(path, p.opts[0], "output", label, id=f"{' '.join(path)} {p.opts[0]} {label}")
        for p in cmd.params:  # positional input files
            if not p.opts[0].startswith("-") and p.name in INPUT_NAMES:
                for label in ("missing", "empty", "binary", "truncated", "wrong type", "directory"):
                    yield pytest.param(path, p.name, "input-arg", label, id=f"{' '.join(path)} <{p.name}> {label}")
        for p in cmd.params:  # plan files (positional or an option) x the plan schema
            if p.name == "plan_file":
                shown = p.opts[0] if p.opts[0].startswith("-") else f"<{p.name}>"
                for label in PLAN_FAULTS:
                    yield pytest.param(path, p.opts[0], "plan", label, id=f"{' '.join(path)} {shown} plan: {label}")


CASES = list(_option_cases())


def _bad_file(label: str, good: Path, tmp: Path) -> Path:
    if label == "missing":
        return tmp / "does-not-exist.json"
    if label == "directory":
        return tmp
    f = tmp / f"bad-{label.replace(' ', '-')}{good.suffix}"
    if label == "empty":
        f.write_bytes(b"")
    elif label == "binary":
        f.write_bytes(bytes(range(256)) * 4)
    elif label == "truncated":
        data = good.read_bytes()
        f.write_bytes(data[: max(1, len(data) // 3)])
    elif label == "wrong type":
        f.write_bytes(b"\x89PNG\r\n\x1a\n" + b"\x00" * 64)
    return f


def _good_input(path: tuple, name: str, f: dict) -> Path:
    if name == "log":
        return f["log"]
    if name == "field":
        return f["field"]
    if name in ("nodes_file",):
        return f["nodes"]
    if name in ("results",):
        return f["sim"]
    if name == "positions":
        return f["nodes"]
    if name in ("flight", "ranges"):
        return f[name]
    return f["bee"] if path[0] == "secure" else f["plan"]


def _replace(argv: list[str], opt: str, value: str) -> list[str]:
    out = list(argv)
    if opt in out:
        out[out.index(opt) + 1] = value
        return out
    return out + [opt, value]


def _one_line(err: str, progress: list[str] | None = None) -> bool:
    """One line besides the progress lines of the run (``LAST_PROGRESS``), and it comes last."""
    progress = LAST_PROGRESS if progress is None else progress
    lines = [ln.strip() for ln in err.strip().splitlines() if ln.strip()]
    rest = [ln for ln in lines if ln not in progress]
    return len(rest) == 1 and lines[-1] == rest[0]


@pytest.mark.parametrize("path,opt,kind,label", CASES)
def test_bad_input_is_one_line_and_exit_2(path, opt, kind, label, files, tmp_path):
    base = _base(path, files)
    if kind == "numeric":
        argv = [*path, *_replace(base, opt, NUMERIC_VALUES[label])]
        code, _, err = _run(argv)
        assert "Traceback" not in err, argv
        assert code in (0, 2), (argv, code, err)
        assert "RuntimeWarning" not in err, (argv, "the arithmetic overflowed: refuse the value", err)
        if label in MUST_REFUSE:
            assert code == 2, (argv, "silently accepted")
            assert not LAST_PROGRESS, (argv, "progress printed before the value was refused", err)
        if code == 2:
            assert _one_line(err), (argv, err)
        return
    if kind in ("input", "input-arg"):
        param = next(p for p in COMMANDS[path].params if (p.opts[0] == opt or p.name == opt))
        bad = _bad_file(label, _good_input(path, param.name, files), tmp_path)
        if kind == "input":
            argv = [*path, *_replace(base, opt, str(bad))]
        else:  # the positional file is the first argument of the base
            good = str(_good_input(path, param.name, files))
            argv = [*path, *[str(bad) if a == good else a for a in base]]
            if str(bad) not in argv:
                argv = [*path, str(bad), *base]
        code, _, err = _run(argv)
        assert "Traceback" not in err and code == 2 and _one_line(err), (argv, code, err)
        return
    if kind == "plan":
        _plan_case(path, opt, label, base, files, tmp_path)
        return
    # outputs: the target must not appear or change
    if label == "missing folder":
        target = tmp_path / "no-such-folder" / "out.file"
    elif label == "directory":
        target = tmp_path / "a-folder"
        target.mkdir()
    else:
        target = Path("/dev/full")
    suffix = {"--plot": ".png", "--log-out": ".csv", "--export": ".plan"}.get(opt, ".json")
    if label == "missing folder":
        target = target.with_suffix(suffix)
    argv = [*path, *_replace(base, opt, str(target))]
    code, _, err = _run(argv)
    assert "Traceback" not in err and code == 2 and _one_line(err), (argv, code, err)
    if label == "missing folder":
        assert not target.parent.exists()
    elif label == "directory":
        assert list(target.iterdir()) == []


def _faulty_plan(good: Path, field: str, value, tmp: Path) -> Path:
    import json

    d = json.loads(good.read_text())
    if not field:
        d = value
    else:
        *head, last = field.split(".")
        node = d
        for k in head:
            node = node[k]
        if value is _DROP:
            node.pop(last, None)
        else:
            node[last] = value
    f = tmp / "faulty-plan.json"
    f.write_text(json.dumps(d))  # NaN is written as Python's json writes it (and reads it back)
    return f


def _plan_case(path, opt, label, base, files, tmp_path):
    bee = path[0] == "secure"
    omni_field, bee_field, value, needle = PLAN_FAULTS[label]
    field = bee_field if bee else omni_field
    good = files["bee"] if bee else files["plan"]
    bad = _faulty_plan(good, field, value, tmp_path)
    if opt.startswith("-"):
        argv = [*path, *_replace(base, opt, str(bad))]
    else:
        argv = [*path, *[str(bad) if a == str(good) else a for a in base]]
        if str(bad) not in argv:
            argv = [*path, str(bad), *base]
    code, _, err = _run(argv)
    assert "Traceback" not in err and code == 2 and _one_line(err), (argv, code, err)
    needle = needle or f"'{field}'"
    assert needle in err, (argv, f"the line should name {needle}", err)


def test_the_suite_covers_every_command():
    covered = {c.values[0] for c in CASES}
    fns = {}
    for p, cmd in COMMANDS.items():  # an alias is covered by its first name
        fns.setdefault(id(getattr(cmd.callback, "__wrapped__", cmd.callback)), p)
    covered |= {p for p, cmd in COMMANDS.items()
                if fns[id(getattr(cmd.callback, "__wrapped__", cmd.callback))] in covered}
    commands_with_options = {p for p, cmd in COMMANDS.items() if any(
        str(q.bare_type()) in ("int", "float") or q.name in INPUT_NAMES
        or (q.name in OUTPUT_NAMES and (p[0], q.name) not in FOLDER_OUTPUTS) for q in cmd.params)}
    assert commands_with_options <= covered, commands_with_options - covered
    assert len(CASES) > 300
    plan_readers = {c.values[0] for c in CASES if c.values[2] == "plan"}
    assert {("plot",), ("export",), ("view",), ("secure", "check"), ("secure", "attack")} <= plan_readers


def test_disk_full_keeps_the_previous_file(tmp_path, monkeypatch):
    """A full disk while writing --out: exit 2, one line, the old plan intact, no temp file left."""
    import errno

    out = tmp_path / "plan.json"
    assert _run(["plan", "omni", "--area", "200x150", "--out", str(out)])[0] == 0
    before = out.read_bytes()

    def full(fd):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(os, "fsync", full)
    code, _, err = _run(["plan", "dir", "--area", "200x150", "--out", str(out)])
    assert code == 2 and "No space left" in err and _one_line(err)
    assert out.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["plan.json"]


# --------------------------------------------------------------------------- fuzzing the parsers

@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.text(max_size=30))
def test_area_strings(text):
    from skyloc.exceptions import SkylocError
    from skyloc.scenario import Area

    try:
        a = Area.parse(text)
    except SkylocError:
        return
    assert np.isfinite([a.qx, a.qy]).all() and a.qx > 0 and a.qy > 0


@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.binary(max_size=300) | st.text(max_size=300).map(str.encode))
def test_deployment_csv(tmp_path_factory, data):
    from skyloc.exceptions import SkylocError
    from skyloc.scenario import load_deployment_csv

    f = tmp_path_factory.mktemp("csv") / "n.csv"
    f.write_bytes(data)
    try:
        pts = load_deployment_csv(f)
    except SkylocError:
        return
    assert pts.ndim == 2 and pts.shape[1] == 2 and np.isfinite(pts).all()


_json = st.recursive(st.none() | st.booleans() | st.floats(allow_nan=True) | st.integers() | st.text(max_size=5),
                     lambda c: st.lists(c, max_size=4) | st.dictionaries(st.text(max_size=8), c, max_size=5),
                     max_leaves=20)
_plan_keys = st.fixed_dictionaries({}, optional={k: _json for k in (
    "algorithm", "waypoints", "scan", "number", "polyline", "altitude", "guarantee", "params")})


@settings(max_examples=200, deadline=None)
@given(_plan_keys)
def test_plan_json(d):
    from skyloc.exceptions import SkylocError
    from skyloc.planning.plan import Plan

    try:
        Plan.from_dict(d)
    except SkylocError:
        pass


@settings(max_examples=100, deadline=None)
@given(st.text(max_size=40))
def test_origin_and_home_strings(text):
    from skyloc.exceptions import SkylocError
    from skyloc.field.geodesy import parse_origin
    from skyloc.planning.catalog import parse_home

    for parse in (parse_origin, parse_home):
        try:
            parse(text)
        except SkylocError:
            pass
