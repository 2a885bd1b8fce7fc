"""The reproduction report: every experiment's figure, numbers, the thesis's beside them, a verdict.

:func:`write_report` turns the :class:`~skyloc.experiments.runner.RunResult` of a run into
``REPORT.md`` (figures linked from the experiment folders) and ``report.html`` (one
self-contained file: figures inline as base64 PNG, styles inline, no script, no network).

Verdict of an experiment (:func:`verdict`), from its report's checkable lines (``holds`` True or
False; lines with ``holds=None`` are informative):

* **reproduced** -- at least one checkable line and every one holds;
* **differs** -- some checkable line does not hold; the failing lines, their notes and the
  docs/decisions section of the experiment give the reason;
* **not checkable** -- the experiment has no checkable line (the thesis prints no number or
  claim we can test, e.g. a purely illustrative figure).
"""

from __future__ import annotations

import base64
import html
import os
import platform
import re
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .._io import atomic_write_text

if TYPE_CHECKING:
    from .registry import Report

__all__ = ["Verdict", "verdict", "write_report", "report_name", "machine_info", "REPRODUCED", "DIFFERS",
           "NOT_CHECKABLE"]

REPRODUCED, DIFFERS, NOT_CHECKABLE = "reproduced", "differs", "not checkable"
_REPO_DOCS = Path(__file__).resolve().parents[3] / "docs"


@dataclass(frozen=True)
class Verdict:
    """The verdict of one experiment: its word, checks held / checkable, and the failing lines."""

    word: str
    held: int
    checkable: int
    failing: tuple

    @property
    def counts(self) -> str:
        """``held/checkable``: how many checkable comparisons hold."""
        return f"{self.held}/{self.checkable}"


def verdict(report: Report) -> Verdict:
    """The :class:`Verdict` of a :class:`~skyloc.experiments.registry.Report` (see the module docstring)."""
    checks = [c for c in report.comparisons if c.holds is not None]
    failing = tuple(c for c in checks if not c.holds)
    if not checks:
        word = NOT_CHECKABLE
    elif failing:
        word = DIFFERS
    else:
        word = REPRODUCED
    return Verdict(word, len(checks) - len(failing), len(checks), failing)


def machine_info() -> dict[str, Any]:
    """Cores and CPU model of this machine (from /proc/cpuinfo on Linux), Python and platform."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text(encoding="utf-8").splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cores": os.cpu_count(), "cpu": cpu, "python": platform.python_version(),
            "platform": platform.platform()}


def _fmt(v: object) -> str:
    import numpy as np

    if isinstance(v, (float, np.floating)):
        return f"{float(v):.6g}"
    if v is None:
        return "—"
    return str(v)


def _md_cell(v: object) -> str:
    return _fmt(v).replace("|", "\\|").replace("\n", " ")


def _decisions_link(path: str, out: Path) -> str | None:
    """``path`` (``docs/decisions/x.md#anchor``) relative to the report's folder, when the docs exist."""
    if not path:
        return None
    file, _, anchor = path.partition("#")
    target = _REPO_DOCS.parent / file
    if not target.is_file():
        return path
    rel = os.path.relpath(target, out)
    return rel + (f"#{anchor}" if anchor else "")


def _reason(v: Verdict, link: str | None) -> str:
    if v.word != DIFFERS:
        return ""
    bits = [f"{c.quantity}: thesis {_fmt(c.thesis)}, ours {_fmt(c.ours)}{(' (' + c.note + ')') if c.note else ''}"
            for c in v.failing[:3]]
    more = f"; and {len(v.failing) - 3} more" if len(v.failing) > 3 else ""
    return "; ".join(bits) + more


def _figures(res) -> list[Path]:
    return [res.outdir / f for f in res.files if f.endswith(".png")]


def _anchor(exp_id: str) -> str:
    return re.sub(r"[^a-z0-9]+", "", exp_id.lower())


def write_report(results: Sequence, out: str | Path, command: str, wall_seconds: float,
                 executor: str = "", seed: int = 0, quick: bool = False,
                 name: str = "REPORT", status: str = "") -> tuple[Path, Path]:
    """Write ``out/<name>.md`` and ``out/<name lower case>.html`` for the run ``results``; return their paths.

    Parameters
    ----------
    results : the :class:`~skyloc.experiments.runner.RunResult` of every experiment run.
    out : folder of the report (the results folder, or docs/reproduction for the committed copy).
    command, wall_seconds, executor, seed, quick : what the header says about the run.
    name : file stem (``REPORT``; quick and other-seed runs use :func:`report_name`).
    status : a line the header puts first when the run is not what ``command`` alone says (a
        partial run: which experiments, why); empty for a complete run.
    """
    from .. import __version__
    from .registry import get

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    mach = machine_info()
    when = time.strftime("%Y-%m-%d %H:%M %Z")
    rows = []
    for res in results:
        exp = get(res.exp_id)
        v = verdict(res.report)
        rows.append((res, exp, v, _decisions_link(exp.decisions, out)))
    counts = {w: sum(1 for *_, v, _ in rows if v.word == w) for w in (REPRODUCED, DIFFERS, NOT_CHECKABLE)}
    header = [
        f"- status: {status}" if status else "",
        f"- date: {when}",
        f"- command: `{command}`",
        f"- wall time: {wall_seconds / 60:.1f} min ({wall_seconds:.0f} s)",
        f"- machine: {mach['cores']} cores, {mach['cpu']}; Python {mach['python']}; {mach['platform']}",
        f"- executor: {executor}" if executor else "",
        f"- skyloc {__version__}, seed {seed}{', quick (reduced sizes)' if quick else ', full sizes'}",
        f"- verdicts: {counts[REPRODUCED]} reproduced, {counts[DIFFERS]} differ, {counts[NOT_CHECKABLE]} not checkable",
    ]
    header = [h for h in header if h]
    md = ["# Reproduction of the thesis: report", "", *header, "",
          "A verdict is *reproduced* when every checkable line of the experiment holds, *differs* when one "
          "does not (the reason and the decision that explains it are given), *not checkable* when the "
          "thesis prints nothing we can test there. Each experiment's folder holds its CSV data and "
          "`summary.md`.", "", "## Verdicts", "",
          "| experiment | title | verdict | checks held | reason |", "|---|---|---|---|---|"]
    for res, exp, v, link in rows:
        reason = _reason(v, link)
        if v.word == DIFFERS and link:
            reason += f" — see [{exp.decisions.partition('#')[0].rpartition('/')[2]}]({link})"
        md.append(f"| [{res.exp_id}](#{_anchor(res.exp_id)}) | {_md_cell(exp.title)} | **{v.word}** | {v.counts} | "
                  f"{_md_cell(reason)} |")
    md.append("")
    for res, exp, v, link in rows:
        md += [f"## {res.exp_id}", "", f"*{exp.title}* — **{v.word}** ({v.counts} checks hold); "
               f"{res.tasks} tasks ({res.reused} from the store); data in `{_rel(res.outdir, out)}/`"
               + (f"; decisions: [{exp.decisions}]({link})" if link else ""), ""]
        for f in _figures(res):
            md += [f"![{f.name}]({_rel(f, out)})", ""]
        if res.report.comparisons:
            md += ["| quantity | thesis | ours | unit | holds | note |", "|---|---|---|---|---|---|"]
            for c in res.report.comparisons:
                holds = "" if c.holds is None else ("yes" if c.holds else "**no**")
                md.append(f"| {_md_cell(c.quantity)} | {_md_cell(c.thesis)} | {_md_cell(c.ours)} | {c.unit} | {holds} "
                          f"| {_md_cell(c.note)} |")
            md.append("")
        for n in res.report.notes:
            md += [n, ""]
    md_path = atomic_write_text(out / f"{name}.md", "\n".join(md))
    html_path = atomic_write_text(out / f"{name.lower()}.html", _html(rows, header, out))
    return md_path, html_path


def report_name(seed: int = 0, quick: bool = False) -> str:
    """The report's file name: ``REPORT`` for the full run at seed 0, ``REPORT-quick``, ...

    ``REPORT-seed<k>``... otherwise (as :func:`~skyloc.experiments.runner.run_folder`: a quick run
    never overwrites the full run's report).
    """
    return "REPORT" + (f"-seed{seed}" if seed else "") + ("-quick" if quick else "")


def _rel(p: Path, out: Path) -> str:
    return Path(os.path.relpath(p, out)).as_posix()


_CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0;font-size:.9em}td,th{border:1px solid #ccc;padding:.25em .5em;
vertical-align:top}th{background:#f3f3f3}img{max-width:100%;border:1px solid #ddd}
.reproduced{color:#176f2c;font-weight:bold}.differs{color:#a33;font-weight:bold}.not{color:#666;font-weight:bold}
.no{color:#a33;font-weight:bold}code{background:#f5f5f5;padding:0 .2em}"""


def _h(v: object) -> str:
    return html.escape(_fmt(v))


def _class(word: str) -> str:
    return {REPRODUCED: "reproduced", DIFFERS: "differs"}.get(word, "not")


def _html(rows, header: list[str], out: Path) -> str:
    def md_inline(text: str) -> str:
        t = html.escape(text)
        return re.sub(r"`([^`]+)`", r"<code>\1</code>", t)

    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>",
             "<title>skyloc: reproduction of the thesis</title>", f"<style>{_CSS}</style></head><body>",
             "<h1>Reproduction of the thesis: report</h1><ul>"]
    parts += [f"<li>{md_inline(h[2:])}</li>" for h in header]
    parts.append("</ul><h2>Verdicts</h2><table><tr><th>experiment</th><th>title</th><th>verdict</th>"
                 "<th>checks held</th><th>reason</th></tr>")
    for res, exp, v, link in rows:
        reason = html.escape(_reason(v, link))
        if v.word == DIFFERS and exp.decisions:
            reason += f" — see <code>{html.escape(exp.decisions)}</code>"
        parts.append(f"<tr><td><a href='#{_anchor(res.exp_id)}'>{res.exp_id}</a></td><td>{html.escape(exp.title)}</td>"
                     f"<td class='{_class(v.word)}'>{v.word}</td><td>{v.counts}</td><td>{reason}</td></tr>")
    parts.append("</table>")
    for res, exp, v, _link in rows:
        parts.append(f"<h2 id='{_anchor(res.exp_id)}'>{res.exp_id}: {html.escape(exp.title)}</h2>"
                     f"<p><span class='{_class(v.word)}'>{v.word}</span> ({v.counts} checks hold); {res.tasks} tasks "
                     f"({res.reused} from the store); data in <code>{html.escape(str(res.outdir))}</code>"
                     + (f"; decisions: <code>{html.escape(exp.decisions)}</code>" if exp.decisions else "") + "</p>")
        for f in _figures(res):
            data = base64.b64encode(f.read_bytes()).decode("ascii")
            parts.append(f"<p><img alt='{html.escape(f.name)}' src='data:image/png;base64,{data}'></p>")
        if res.report.comparisons:
            parts.append("<table><tr><th>quantity</th><th>thesis</th><th>ours</th><th>unit</th><th>holds</th>"
                         "<th>note</th></tr>")
            for c in res.report.comparisons:
                holds = "" if c.holds is None else ("yes" if c.holds else "<span class='no'>no</span>")
                parts.append(f"<tr><td>{html.escape(c.quantity)}</td><td>{_h(c.thesis)}</td><td>{_h(c.ours)}</td>"
                             f"<td>{html.escape(c.unit)}</td><td>{holds}</td><td>{html.escape(c.note)}</td></tr>")
            parts.append("</table>")
        parts += [f"<p>{md_inline(n)}</p>" for n in res.report.notes]
    parts.append("</body></html>")
    return "\n".join(parts)
