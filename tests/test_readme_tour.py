"""The README's "A short tour" is a test: every command, in order, in a fresh folder, exits 0.

The commands are read from README.md itself (the first ``sh`` block after the heading), so the
README cannot drift from the tool: a renamed option, a file a command needs that no earlier
command writes, or a crash fails here. The folder holds only a link to ``examples/`` (the tour
runs from the repository's folder). The tour's sizes are small; a hang guard, no time limit.
"""

import os
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SKYLOC = str(Path(sys.executable).with_name("skyloc"))
#: A hang guard per command only (the tour takes seconds a command on an idle machine).
HANG_S = 1800


def tour_commands(readme: Path = ROOT / "README.md") -> list[list[str]]:
    """The ``skyloc ...`` lines of the tour's shell block, split as the shell would (comments dropped)."""
    text = readme.read_text()
    tour = text[text.index("## A short tour"):]
    block = tour[tour.index("```sh\n") + 6:]
    block = block[:block.index("```")]
    return [shlex.split(line, comments=True) for line in block.splitlines()
            if line.strip().startswith("skyloc ")]


def test_the_tour_is_read_from_the_readme():
    cmds = tour_commands()
    assert len(cmds) >= 15 and all(c[0] == "skyloc" for c in cmds)
    assert ["skyloc", "export", "plan.json"] == cmds[2][:3]


@pytest.mark.slow
def test_every_tour_command_works_in_order_in_a_fresh_folder(tmp_path):
    (tmp_path / "examples").symlink_to(ROOT / "examples", target_is_directory=True)
    env = {**os.environ, "MPLBACKEND": "Agg"}
    for cmd in tour_commands():
        p = subprocess.run([SKYLOC, *cmd[1:]], cwd=tmp_path, env=env, capture_output=True, text=True,
                           timeout=HANG_S)
        assert p.returncode == 0, (" ".join(cmd), p.returncode, p.stderr[-2000:])
        assert "Traceback" not in p.stderr
    for written in ("plan.json", "field_dir.plan", "mission.waypoints", "log.csv", "compare.png", "positions.csv",
                    "mission.html"):
        assert (tmp_path / written).is_file(), written
