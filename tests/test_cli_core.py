import json
import subprocess
import sys

from typer.testing import CliRunner

from skyloc.cli.main import app

runner = CliRunner()


def test_reproduce_list_json():
    res = runner.invoke(app, ["reproduce", "--list", "--json"])
    assert res.exit_code == 0
    ids = [e["id"] for e in json.loads(res.stdout)]
    assert "fig3.9" in ids


def test_reproduce_one_json(tmp_path):
    res = runner.invoke(app, ["reproduce", "fig3.9", "--quick", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0
    d = json.loads(res.stdout)
    assert d["id"] == "fig3.9" and d["comparisons"]


def test_unknown_experiment_is_exit_2_one_line():
    # The real entry point: SkylocError -> one line on stderr, exit code 2, no traceback.
    p = subprocess.run([sys.executable, "-m", "skyloc.cli.main", "reproduce", "fig9.99"],
                       capture_output=True, text=True)
    assert p.returncode == 2
    assert "Unknown experiment" in p.stderr and "Traceback" not in p.stderr


def test_demo_writes_png(tmp_path):
    res = runner.invoke(app, ["demo", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.stdout
    d = json.loads(res.stdout)
    assert d["error_model"] and (tmp_path / "error_model.png").is_file()
