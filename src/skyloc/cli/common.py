"""Options shared by the commands, generated from the one declaration of each parameter.

:func:`option` turns a :class:`~skyloc.planning.contract.Param` of :mod:`skyloc.planning.params`
into a typer option: its name and aliases, its help with its constraint, and a callback that checks
the value against that constraint while the command line is parsed (a :class:`ParameterError`
naming the option: one line, exit 2). ``--eps-s`` means the same, within the same bound, in every
command; a command may give another default or a help sentence of its own, never another bound.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import typer

from ..planning.contract import Param
from ..planning.params import (
    ALTITUDE,
    AREA,
    CELL,
    EPS_S,
    GAMMA_D,
    GAMMA_H,
    IW,
    MISSIONS,
    NODES,
    PRECISION,
    RANGE,
)
from ..planning.params import SEED as _SEED
from ..scenario import Area, Drone, Radio, Scenario
from .choices import completer

__all__ = ["option", "AreaOpt", "AltitudeOpt", "RangeOpt", "PrecisionOpt", "IwOpt", "EpsSOpt", "GammaDOpt",
           "GammaHOpt", "JsonOpt", "OutOpt", "PlotOpt", "NodesOpt", "MissionsOpt", "SeedOpt",
           "DeploymentOpt", "CellOpt", "NodesFileOpt", "build_scenario", "param_option", "fixed_option",
           "generated_command"]


def _checker(p: Param):
    def check(value: Any) -> Any:
        return p.check(value)

    return check


def option(p: Param, help: str | None = None, optional: bool = False, names: tuple[str, ...] | None = None,
           complete: Any = None) -> Any:
    """The typer annotation of the parameter ``p`` (see the module docstring).

    Parameters
    ----------
    p : Param
        The declaration (name, option, kind, default, help, unit, constraint).
    help : str, optional
        The command's own help sentence (what the option does there); the constraint is appended.
    optional : bool
        The command's default is None (e.g. "take the threat model's value") though ``p``'s is not.
    names : tuple of str, optional
        Extra spellings the command accepts (kept from earlier releases), besides ``p.option``.
    complete : callable, optional
        What shell completion offers (a function returning the values; default: ``p.choices``).

    Returns
    -------
    typing.Annotated
        ``Annotated[kind, typer.Option(...)]``; the command gives the default (``p.default`` or its own).

    Examples
    --------
    >>> from skyloc.planning.params import EPS_S
    >>> info = option(EPS_S).__metadata__[0]
    >>> info.help
    'Instrumental slant precision eps_s (m). [> 0 and <= 100 m]'
    >>> info.callback(0.0)
    Traceback (most recent call last):
    ...
    skyloc.exceptions.ParameterError: --eps-s must be > 0 and <= 100 m. Got 0.0.
    """
    rule = p.rule()
    text = (p.help if help is None else help) + (f" [{rule}]" if rule else "")
    if p.kind is bool:
        return Annotated[bool, typer.Option(f"{p.option}/--no-{p.option[2:]}", help=text)]
    kind = p.kind if p.kind in (int, float, str) else str
    ann = (kind | None) if (optional or p.default is None) else kind
    values = complete if complete is not None else p.choices
    return Annotated[ann, typer.Option(p.option, *p.aliases, *(names or ()), help=text, callback=_checker(p),
                                       autocompletion=completer(values) if values else None)]


AreaOpt = option(AREA)
AltitudeOpt = option(ALTITUDE)
RangeOpt = option(RANGE)
PrecisionOpt = option(PRECISION)
IwOpt = option(IW)
EpsSOpt = option(EPS_S)
GammaDOpt = option(GAMMA_D)
GammaHOpt = option(GAMMA_H)
JsonOpt = Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")]
OutOpt = Annotated[Path | None, typer.Option("--out", "-o", help="Write the result (JSON) to this file.")]
PlotOpt = Annotated[Path | None, typer.Option("--plot", help="Write a PNG plot to this file.")]
NodesOpt = option(NODES)
MissionsOpt = option(MISSIONS)
SeedOpt = option(_SEED, help="Master seed; mission i is reproducible alone.")
DeploymentOpt = Annotated[Literal["cells", "uniform"], typer.Option(
    "--deployment", help="'cells' (one per cell, Sec. 4.4) or 'uniform'.")]
CellOpt = option(CELL)
NodesFileOpt = Annotated[Path | None, typer.Option(
    "--nodes-file", help="CSV deployment (x,y per line) instead of random ones.")]


def build_scenario(area: str, altitude: float, range_: float, eps_s: float = 0.10,
                   gamma_d: float = 0.0, gamma_h: float = 0.0, error: str = "uniform") -> Scenario:
    """Scenario from CLI values (raises SkylocError on bad values)."""
    return Scenario(Area.parse(area), Radio(r=range_, eps_s=eps_s, error=error),
                    Drone(h=altitude, gamma_d=gamma_d, gamma_h=gamma_h))


_DEFAULT: Any = object()


def param_option(p: Param, default: Any = _DEFAULT, **how: Any) -> inspect.Parameter:
    """A keyword-only parameter of a generated command: ``p``'s option (:func:`option`, ``how`` its
    arguments), named ``p.name``, defaulting to ``p.default`` unless the command gives its own."""
    return inspect.Parameter(p.name, inspect.Parameter.KEYWORD_ONLY, annotation=option(p, **how),
                             default=p.default if default is _DEFAULT else default)


def fixed_option(name: str, annotation: Any, default: Any) -> inspect.Parameter:
    """A keyword-only parameter of a generated command with a typer annotation of its own (flags, paths, choices)."""
    return inspect.Parameter(name, inspect.Parameter.KEYWORD_ONLY, default=default, annotation=annotation)


def generated_command(fn: Callable[..., Any], params: Sequence[inspect.Parameter], doc: str) -> Callable[..., None]:
    """A function typer can read: the keyword-only ``params`` (first of a name wins), calling ``fn(**values)``."""
    seen: dict[str, inspect.Parameter] = {}
    for p in params:
        seen.setdefault(p.name, p)

    def command(**kw: Any) -> None:
        fn(**kw)

    command.__signature__ = inspect.Signature(list(seen.values()))  # type: ignore[attr-defined]
    command.__doc__ = doc
    command.__module__ = fn.__module__  # the command module it belongs to (tests/test_cli_robustness.py reads it)
    return command
