"""Shell completion (``skyloc --install-completion``) and the options whose values are a fixed set.

A fixed set is a choice of the command line (typer ``Literal``): checked, listed in ``--help`` and
completed; each such set is the library's own constant (compared here, so the two cannot drift).
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _complete(words: str) -> list[str]:
    """What bash completion offers for the last (possibly empty) word of ``words``."""
    env = dict(os.environ, _SKYLOC_COMPLETE="complete_bash", COMP_WORDS=words,
               COMP_CWORD=str(len(words.split()) - (0 if words.endswith(" ") else 1)))
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-c", "from skyloc.cli.entry import main; main()"], env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.split()


def test_fixed_sets_are_the_librarys():
    from skyloc.cli.secure import BEES
    from skyloc.connectivity.graphs import BUILDERS
    from skyloc.field.export import FORMATS
    from skyloc.field.mavlink import ALTITUDE_FRAMES, FIRMWARES, TERRAIN_FRAME
    from skyloc.secure.threat import PRESETS

    for words, values in [("skyloc export p.json --format ", FORMATS),
                          ("skyloc export p.json --firmware ", FIRMWARES),
                          ("skyloc export p.json --altitude-frame ", {**ALTITUDE_FRAMES, **TERRAIN_FRAME}),
                          ("skyloc connectivity --model ", ("fading", "ideal", "omni")),
                          ("skyloc connectivity --method ", BUILDERS),
                          ("skyloc secure attack --planner ", BEES),
                          ("skyloc secure attack --threat-model ", PRESETS)]:
        assert _complete(words) == list(values), words
    assert {"omni", "dir", "rf"} <= set(_complete("skyloc sweep "))


@pytest.mark.parametrize(("words", "expected"), [
    ("skyloc pl", {"plan", "plot"}),
    ("skyloc export plan.json --firmware ", {"px4", "ardupilot"}),
    ("skyloc export plan.json --format k", {"kml"}),
    ("skyloc plan omni --scan-direction ", {"auto", "x", "y"}),               # a registry parameter
    ("skyloc secure attack --strategy opt", {"optimizing"}),                 # repeatable option
    ("skyloc secure attack --tsp two", {"two-opt"}),                         # the TSP registry
    ("skyloc plan auto --antennas ", {"omni", "dir", "both"}),
    ("skyloc simulate omni --deployment ", {"cells", "uniform"}),
    ("skyloc reproduce fig7.1", {f"fig7.{i}" for i in range(10, 17)}),         # the experiment registry
    ("skyloc compare omni r", {"rf", "random-waypoint"}),
])
def test_completion_offers_the_values(words, expected):
    assert set(_complete(words)) == expected


def test_show_completion_prints_a_bash_script():
    # typer detects the shell from the process's ancestors (shellingham), not from $SHELL: under
    # `make` (a recipe run by /bin/sh, or no shell at all) or a job re-parented to init, that finds
    # no supported shell and prints "Shell  not supported". typer's own test switch turns the
    # detection off and takes the shell as the option's value, so the test names bash itself.
    env = dict(os.environ, _TYPER_COMPLETE_TEST_DISABLE_SHELL_DETECTION="1")
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-m", "skyloc", "--show-completion", "bash"], env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "complete -o default -F _skyloc_completion skyloc" in proc.stdout
    assert "_SKYLOC_COMPLETE=complete_bash" in proc.stdout


def test_a_value_outside_the_set_is_one_line_and_exit_2(tmp_path):
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT / "src"), env.get("PYTHONPATH", "")])
    proc = subprocess.run([sys.executable, "-m", "skyloc", "connectivity", "--model", "laser"], env=env,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "'laser' is not one of 'fading', 'ideal', 'omni'" in lines[0], proc.stderr
