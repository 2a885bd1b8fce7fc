"""Help and small CLI contracts (issue 23): defaults shown, flags look like flags, 80 columns never cut,
``--quiet`` after the subcommand, Ctrl-C says only what was kept, sorties counted from 1, CIs >= 0."""

import io
import re
from contextlib import redirect_stdout

import pytest
from typer.main import get_command

from skyloc.cli.main import app, main
from skyloc.cli.output import print_sorties, print_table, settings
from skyloc.mission.metrics import mean_ci95


def _walk(cmd, path=()):
    # list_commands/get_command, not .commands: the root and the plan/simulate groups load lazily (issue 27)
    if hasattr(cmd, "list_commands"):
        for name in cmd.list_commands(None):
            yield from _walk(cmd.get_command(None, name), (*path, name))
    else:
        yield path, cmd


COMMANDS = dict(_walk(get_command(app)))
assert len(COMMANDS) > 30, "the walk over the lazy command groups found too few commands"


def _help(path, monkeypatch) -> str:
    monkeypatch.setenv("COLUMNS", "80")
    out = io.StringIO()
    code = 0
    with redirect_stdout(out):
        try:
            main([*path, "--help"])
        except SystemExit as exc:
            code = exc.code
    assert code == 0
    return out.getvalue()


@pytest.mark.parametrize("path", list(COMMANDS), ids=[" ".join(p) for p in COMMANDS])
def test_help_shows_every_default_fits_80_columns_and_flags_take_no_value(path, monkeypatch):
    text = _help(path, monkeypatch)
    assert max(len(ln) for ln in text.splitlines()) <= 80, "help wider than 80 columns"
    flat = " ".join(text.split())
    assert "<bool>" not in flat, "a flag shown as taking a value"
    blocks = _option_blocks(text)
    for p in COMMANDS[path].params:
        if getattr(p, "is_flag", False) or not p.opts[0].startswith("-") or p.default is None:
            continue
        block = blocks[p.opts[0]]
        assert "[default:" in block, (p.opts, block)


def _option_blocks(text: str) -> dict[str, str]:
    """Each option's help (click's layout: ``  -r, --range <float>  help...``, continued indented)."""
    blocks, names = {}, []
    for ln in text.splitlines():
        if re.match(r"^  -", ln):
            head = ln.strip().split("  ")[0]
            names = [w.strip(",") for w in head.split() if w.startswith("-")]
            for n in names:
                blocks[n] = ln.strip()
        elif ln.startswith("   ") and names:
            for n in names:
                blocks[n] += " " + ln.strip()
        else:
            names = []
    return blocks


def test_hand_written_defaults_are_not_eaten_as_markup(monkeypatch):
    flat = " ".join(_help(("plan", "omni"), monkeypatch).split())
    assert "default 90 (x east)" in flat and "default: the path's start" in flat
    # bracketed text starting with a letter was eaten by rich markup: the declared constraints too
    assert "[one of auto, y, x]" in flat and "[>= -360 and <= 360 deg]" in flat


def test_quiet_works_after_the_subcommand_too():
    assert not any(o in ("--quiet", "-q") for cmd in COMMANDS.values() for p in cmd.params for o in p.opts)
    for argv in (["--quiet", "precision", "--ground-distance", "20"], ["precision", "--ground-distance", "20", "-q"]):
        settings.quiet = False
        with redirect_stdout(io.StringIO()):
            main(argv)
        assert settings.quiet


def test_ctrl_c_says_only_what_was_kept(monkeypatch, capsys):
    import skyloc.cli.main as cli

    def interrupted(**_):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "app", interrupted)
    with pytest.raises(SystemExit) as exc:
        main(["compare"])
    assert exc.value.code == 130 and capsys.readouterr().err.strip() == "interrupted"

    def kept(**_):
        settings.interrupt_note = "the finished tasks are kept in x/tasks.sqlite"
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "app", kept)
    with pytest.raises(SystemExit):
        main(["reproduce"])
    assert capsys.readouterr().err.strip() == "interrupted: the finished tasks are kept in x/tasks.sqlite"


def test_tables_wrap_at_80_columns_never_cut(monkeypatch, capsys):
    from rich.console import Console

    import skyloc.cli.output as output

    monkeypatch.setattr(output, "console", Console(width=80, file=io.StringIO()))
    print_table("t", ["quantity", "omni", "dir", "scan"],
                [("measurements_per_node", "220.6", "3.4", "233.3"), ("ci95", "[0.02289, 0.191]", "[0.1, 0.2]", "")])
    text = output.console.file.getvalue()
    assert "…" not in text and max(len(ln) for ln in text.splitlines()) <= 80
    assert "measurements_per_node" in "".join(ln.strip("│ ").split("│")[0].strip() for ln in text.splitlines())


def test_sorties_are_counted_from_1_as_the_files(monkeypatch):
    from rich.console import Console

    import skyloc.cli.output as output

    monkeypatch.setattr(output, "console", Console(width=120, file=io.StringIO()))
    print_sorties({"method": "m", "makespan_s": 10, "sorties": [
        {"drone": 0, "length_m": 1000.0, "flight_time_s": 5.0}, {"drone": 1, "length_m": 900.0, "flight_time_s": 4.0}]})
    rows = [ln for ln in output.console.file.getvalue().splitlines() if "1.00" in ln or "0.90" in ln]
    assert [ln.split("│")[1].strip() for ln in rows] == ["1", "2"]
    assert [ln.split("│")[2].strip() for ln in rows] == ["1", "2"]


def test_an_error_ci_never_goes_below_zero():
    m, (lo, hi) = mean_ci95([0.01, 0.2])
    assert lo < 0  # Student-t with 2 missions
    m0, (lo0, hi0) = mean_ci95([0.01, 0.2], lower=0.0)
    assert (m0, hi0) == (m, hi) and lo0 == 0.0
    assert mean_ci95([0.5, 0.51, 0.52], lower=0.0)[1] == mean_ci95([0.5, 0.51, 0.52])[1]  # untouched above 0
