"""The last bad inputs of issue 23: each is one line and exit 2, refused before any work.

The bees on huge areas and node counts (a guard with the estimate, like the other planners),
absurd fading parameters and node counts in ``connectivity`` / ``antenna table``, an empty entry
in ``antenna table --n``, and ``demo --out`` naming a file or a place that cannot be created.
"""

import pytest

from skyloc.cli.main import main
from skyloc.guards import MAX_WAYPOINTS, estimate_localizer_bee_waypoints
from skyloc.planning.bees import localizer_grid
from skyloc.scenario import Area


@pytest.mark.parametrize("qx,qy,r,h", [(300, 300, 100, 30), (1000, 170, 60, 20), (90, 400, 120, 10),
                                       (2500, 1800, 150, 30), (10, 10, 100, 99)])
def test_the_localizer_bee_estimate_bounds_the_real_lattice(qx, qy, r, h):
    est = estimate_localizer_bee_waypoints(qx, qy, r, h)
    real = len(localizer_grid(Area(qx, qy), r, h).waypoints)
    assert real <= est <= 3 * real + 10


def _run(argv, capsys):
    try:
        main(argv)
        code = 0
    except SystemExit as exc:
        code = exc.code
    out, err = capsys.readouterr()
    return code, out, err


REFUSED = [
    (["secure", "plan", "localizer-bee", "--area", "1000000x1000000", "--honest-nodes", "0"],
     f"waypoints (limit {MAX_WAYPOINTS:,})"),
    (["plan", "localizer-bee", "--area", "1e7x1e7"], "The LocalizerBee plan would have"),
    (["secure", "attack", "--area", "1000000x1000000", "--attacks", "1"], "The LocalizerBee plan would have"),
    (["secure", "plan", "verifier-bee", "--nodes", "100000000"], "A verification plan of 100,000,000 priors"),
    (["secure", "plan", "precise-verifier-bee", "--nodes", "1000000"], "use fewer --nodes"),
    (["secure", "attack", "--planner", "verifier-bee", "--nodes", "1000000"], "use fewer --nodes"),
    (["antenna", "table", "--n", "16,,32"], "no empty entry"),
    (["antenna", "table", "--n", "16,32,"], "no empty entry"),
    (["antenna", "table", "--n", "1000000000000000000"], "in [2, 65536]"),
    (["connectivity", "--nodes", "300", "--n", "1000000000000000000"], "in [2, 65536]"),
    (["connectivity", "--nodes", "300", "--model", "ideal", "--n", "100000000000"], "in [2, 65536]"),
    (["connectivity", "--nodes", "300000000"], "--nodes must be an integer in [2, 10,000,000]"),
]


@pytest.mark.parametrize("argv,needle", REFUSED, ids=[" ".join(a)[:60] for a, _ in REFUSED])
def test_absurd_sizes_are_one_line_exit_2(argv, needle, capsys):
    code, out, err = _run(argv, capsys)
    assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, (code, err)


def test_demo_out_naming_a_file_or_an_impossible_place(tmp_path, capsys):
    f = tmp_path / "a-file"
    f.write_text("keep me")
    for target, needle in ((f, "is a file, not a folder"), (f / "sub", "cannot create the folder")):
        code, out, err = _run(["demo", "--out", str(target)], capsys)
        assert code == 2 and needle in err and len(err.strip().splitlines()) == 1, (code, err)
    assert f.read_text() == "keep me"
