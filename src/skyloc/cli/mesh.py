"""CLI commands of this area (registered by :func:`register`)."""

from __future__ import annotations

import typer


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add this module's commands to the main app or to a shared group (``groups['plan']``, ...)."""
