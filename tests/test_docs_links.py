"""The Markdown pages' links resolve offline (tools/check_links.py); the checker catches each kind of break.

The Sphinx build of the API reference (``make docs``, warnings as errors) runs from .ci/run: it
takes a minute or two on this machine, too long for the suite.
"""

import importlib.util
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("check_links", ROOT / "tools" / "check_links.py")
check_links = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_links)


def test_every_markdown_link_of_the_repository_resolves():
    pages = check_links.pages()
    assert ROOT / "README.md" in pages and ROOT / "docs" / "reproduction" / "REPORT.md" in pages
    problems = [msg for p in pages for msg in check_links.broken(p)]
    assert not problems, "\n".join(problems)


def test_the_report_shows_the_committed_figures():
    report = ROOT / "docs" / "reproduction" / "REPORT.md"
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report.read_text())
    assert len(images) >= 20
    for img in images:
        dest = (report.parent / img).resolve()
        assert dest.is_relative_to(report.parent) and dest.is_file(), img
    tracked = check_links.committed(ROOT)
    if tracked is not None:  # a git checkout: the figures are committed, not left by a run
        assert all((report.parent / img).resolve() in tracked for img in images)


def test_the_checker_catches_missing_files_outside_links_and_bad_anchors(tmp_path):
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "fig.png").write_bytes(b"png")
    (tmp_path / "docs" / "other.md").write_text("# Other page\n\n## 7. Analytic figures (Figs. 4.4, 7.10)\n")
    page = tmp_path / "docs" / "page.md"
    page.write_text("\n".join([
        "# Title",
        "![ok](fig.png) [ok](other.md#7-analytic-figures-figs-44-710) [ok](#title) [web](https://example.org/x)",
        "![gone](missing.png)",
        "[out](../../results-fresh/fig.png)",
        "[anchor](other.md#analytic-figures)",
        "`[in code](nowhere.md)`",
        "```",
        "[in a block](nowhere.md)",
        "```",
    ]))
    problems = check_links.broken(page, root=tmp_path)
    assert [p.split(": ", 1)[0] for p in problems] == ["docs/page.md:3", "docs/page.md:4", "docs/page.md:5"]
    assert "no such file" in problems[0]
    assert "outside the repository" in problems[1]
    assert "no heading with anchor #analytic-figures" in problems[2]


def test_slug_follows_githubs_rule():
    assert check_links.slug("11. What our numbers say about Figs. 6.4–6.6 (seed 0, `skyloc reproduce "
                            "fig6.4|fig6.5|fig6.6`)") == \
        "11-what-our-numbers-say-about-figs-6466-seed-0-skyloc-reproduce-fig64fig65fig66"
    assert check_links.slug("fig2.4") == "fig24"
    assert check_links.slug("The `beta_min` of [DIR](x.md)") == "the-beta_min-of-dir"


def test_the_reference_has_the_api_and_the_projects_pages():
    index = (ROOT / "docs" / "index.md").read_text()
    for page in ("api", "architecture", "decisions", "reproduction/REPORT", "decisions/*"):
        assert f"\n{page}\n" in index, page
    conf = (ROOT / "docs" / "conf.py").read_text()
    assert '"numpydoc"' in conf and '"sphinx.ext.autosummary"' in conf and "skyloc.__all__" in conf
