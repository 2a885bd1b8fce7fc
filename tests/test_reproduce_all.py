"""`skyloc reproduce all --quick` end to end (2 worker processes): every experiment, the report with
a verdict for each, a self-contained HTML, and a rerun that recomputes nothing."""

import json
import re

from typer.testing import CliRunner

from skyloc.cli.main import app
from skyloc.experiments import all_experiments
from skyloc.experiments.report import DIFFERS, NOT_CHECKABLE, REPRODUCED

runner = CliRunner()


def test_reproduce_all_quick_writes_the_report(tmp_path):
    res = runner.invoke(app, ["reproduce", "all", "--quick", "--jobs", "2", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    runs = json.loads(res.stdout)
    ids = [e.id for e in all_experiments()]
    assert [r["id"] for r in runs] == ids
    assert {"fig4.4", "fig4.5", "fig7.10", "fig7.11"} <= set(ids)
    md = (tmp_path / "REPORT-quick.md").read_text()
    assert not (tmp_path / "REPORT.md").exists()  # a quick run never overwrites the full run's report
    table = md.split("## Verdicts", 1)[1].split("\n## ", 1)[0]
    for i in ids:
        row = next(line for line in table.splitlines() if line.startswith(f"| [{i}]"))
        assert re.search(rf"\*\*({REPRODUCED}|{DIFFERS}|{NOT_CHECKABLE})\*\*", row), row
    for i in ("fig4.4", "fig4.5", "fig7.10", "fig7.11", "tab4.1", "tab7.2"):
        assert f"**{REPRODUCED}**" in next(line for line in table.splitlines() if line.startswith(f"| [{i}]"))
    # tab6.1 differs because the thesis misprints gamma_f(256): the reason and the decision are given
    tab61 = next(line for line in table.splitlines() if line.startswith("| [tab6.1]"))
    assert f"**{DIFFERS}**" in tab61 and "gamma_f n=256" in tab61 and "decisions/ch6.md" in tab61
    html = (tmp_path / "report-quick.html").read_text()
    pngs = [p for p in tmp_path.glob("*-quick/*.png")]
    assert html.count("src='data:image/png;base64,") == len(pngs) > 20
    assert not re.search(r"(src|href)=['\"]?(https?:|//)", html) and "<script" not in html and "<link" not in html
    # a rerun takes every task from the store
    again = runner.invoke(app, ["reproduce", "fig4.6", "--quick", "--jobs", "1", "--out", str(tmp_path), "--json"])
    d = json.loads(again.stdout)
    assert d["tasks"] > 0 and d["tasks_reused"] == d["tasks"]
