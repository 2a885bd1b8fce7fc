"""The demo shown by ``make demo`` (grown by each planner as it lands)."""

from __future__ import annotations

from pathlib import Path


def run_demo(out: str | Path) -> dict:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    return {"tables": [], "lines": ["(demo under construction)"], "json": {}}
