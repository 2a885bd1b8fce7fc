"""CLI of the directional-mesh area (ch. 6): ``skyloc antenna table`` and ``skyloc connectivity``.

``skyloc antenna table`` prints Table 6.1 (``--json``: a list of rows with keys ``n, theta_deg,
g0_fading, gamma_ideal, alpha_ideal, gamma_fading, alpha_fading``).

``skyloc connectivity`` builds one DF-RGG / DI-RGG / omnidirectional RGG and reports its largest
component. For ``--model ideal`` the sector half-width is ``theta(n) = arccos(2^(-1/n))`` of
``--n`` (the association of Table 6.1) unless ``--theta-deg`` gives it directly.
"""

from __future__ import annotations

import math
import time
from typing import Annotated, Literal

import typer

from ..exceptions import ParameterError
from ..planning.params import NODES, SEED
from .common import option
from .output import emit_json, print_table

__all__ = ["antenna_table", "connectivity_cmd", "register"]

JsonOpt = Annotated[bool, typer.Option("--json", help="Machine-readable JSON on stdout.")]

#: Largest fading parameter n (8 x the thesis's largest, 8192): the beam is then 0.26 degrees wide, and
#: beyond ~1e15 theta(n) = arccos(2^(-1/n)) rounds to 0 in double precision.
MAX_N = 65536
#: Largest mesh (20 x the default, 100 x the thesis's largest m = 1e5); the memory guard comes on top.
MAX_NODES = 10_000_000


def _check_n(n: int, where: str) -> int:
    if not 2 <= n <= MAX_N:
        raise ParameterError(f"The 'n' parameter of {where} must be an even integer in [2, {MAX_N}] (the thesis "
                             f"uses 16 to 8192). Got {n} instead.")
    return n


def _parse_ns(text: str) -> list[int]:
    items = [t.strip() for t in text.split(",")]
    if not any(items):
        raise ParameterError("The 'n' parameter of antenna table must list at least one even integer. "
                             f"Got {text!r} instead.")
    try:
        if "" in items:
            raise ValueError
        ns = [int(t) for t in items]
    except ValueError:
        raise ParameterError(f"The 'n' parameter of antenna table must be a comma-separated list of "
                             f"even integers like 16,32,64 (no empty entry). Got {text!r} instead.") from None
    return [_check_n(v, "antenna table") for v in ns]


def antenna_table(
    n: Annotated[str, typer.Option("--n", help="Comma-separated fading parameters (even).")] =
    "16,32,64,128,256,512,1024,2048,4096,8192",
    numeric: Annotated[bool, typer.Option("--numeric", help="Also gamma_f by quadrature of Eq. (6.11).")] = False,
    json_: JsonOpt = False,
) -> None:
    """Table 6.1: theta(n), gamma and optimal power alpha* of the ideal and fading models."""
    from ..model.gain import table_6_1

    rows = table_6_1(_parse_ns(n), numeric=numeric)
    if json_:
        emit_json(rows)
        return
    cols = ["n", "theta_deg", "g0_fading", "gamma_ideal", "alpha_ideal", "gamma_fading", "alpha_fading"]
    heads = ["n", "theta°", "G_f(0)", "gamma_i", "alpha_i*", "gamma_f", "alpha_f*"]
    if numeric:
        cols += ["gamma_fading_numeric"]
        heads += ["gamma_f quad"]
    print_table("Table 6.1 (gamma_f in closed form)", heads,
                [[r["n"]] + [f"{r[c]:.4g}" for c in cols[1:]] for r in rows])


def connectivity_cmd(
    model: Annotated[Literal["fading", "ideal", "omni"],
                     typer.Option("--model", help="Gain model (Sec. 6.2).")] = "fading",
    n: Annotated[int, typer.Option("--n", help="Fading parameter n (even); for ideal: theta = theta(n).")] = 64,
    theta_deg: Annotated[float | None, typer.Option(
        "--theta-deg", help="Ideal sector half-width (degrees), instead of theta(n).")] = None,
    nodes: option(NODES, help="Number of nodes m.") = 500_000,
    alpha: Annotated[float | None, typer.Option("--alpha", help="Power level alpha (fraction of P_T^o).")] = None,
    optimal: Annotated[bool, typer.Option("--optimal", help="Use the optimal power alpha* (the default).")] = False,
    c: Annotated[float | None, typer.Option("--c", help="c(m) of Eq. (6.5); default log log m.")] = None,
    method: Annotated[Literal["fast", "naive", "brute"],
                      typer.Option("--method", help="Edge builder (the same edges).")] = "fast",
    seed: option(SEED, help="Seed of the deployment.") = 0,
    json_: JsonOpt = False,
) -> None:
    """Build one directional random geometric graph and report its largest component (Sec. 6.5)."""
    from ..connectivity import mesh_connectivity, sample_mesh
    from ..model.gain import FadingGain, IdealGain, OmniGain

    if alpha is not None and optimal:
        raise ParameterError("Give either --alpha or --optimal, not both.")
    if not 2 <= nodes <= MAX_NODES:
        raise ParameterError(f"--nodes must be an integer in [2, {MAX_NODES:,}]. Got {nodes:,}.")
    if model != "omni" and theta_deg is None:
        _check_n(n, "connectivity")
    from ..guards import check_memory

    # positions, orientations, the edge list (mean degree ~ c(m) + log m) and component labels
    check_memory(nodes * (64.0 + 16.0 * (math.log(nodes) + 8)), f"A mesh of {nodes:,} nodes", "use fewer --nodes")
    gain: FadingGain | IdealGain | OmniGain
    if model == "fading":
        if theta_deg is not None:
            raise ParameterError("--theta-deg applies to --model ideal only; use --n for the fading model.")
        gain = FadingGain(n)
    elif model == "ideal":
        gain = IdealGain(math.radians(theta_deg)) if theta_deg is not None else IdealGain.matching(n)
    elif model == "omni":
        gain = OmniGain()
    else:
        raise ParameterError(
            f"The 'model' parameter of connectivity must be fading, ideal or omni. Got {model!r} instead.")
    if method not in ("fast", "naive", "brute"):
        raise ParameterError(
            f"The 'method' parameter of connectivity must be fast, naive or brute. Got {method!r} instead.")
    cval = math.log(math.log(nodes)) if c is None else c
    if nodes < 3 and c is None:
        cval = 0.0
    t0 = time.perf_counter()
    mesh = sample_mesh(nodes, gain, alpha, c=cval, seed=seed)
    res = mesh_connectivity(mesh, method)
    seconds = time.perf_counter() - t0
    out = {
        "model": model, "nodes": nodes, "edges": res.edges,
        "largest_component_fraction": res.largest_component_fraction,
        "components": res.components, "isolated": res.isolated,
        "alpha": mesh.alpha, "alpha_opt": gain.alpha_opt, "gamma": gain.gamma,
        "n": gain.n if isinstance(gain, FadingGain) else (n if model == "ideal" and theta_deg is None else None),
        "theta_deg": None if isinstance(gain, OmniGain) else math.degrees(gain.theta),
        "g0": gain.g0, "c": cval, "r_o": mesh.r_o, "max_range": mesh.max_range,
        "method": method, "seed": seed, "seconds": seconds,
    }
    if json_:
        emit_json(out)
        return
    print_table(f"connectivity ({model})", ["quantity", "value"],
                [(k, v) for k, v in out.items() if v is not None])


def register(app: typer.Typer, groups: dict[str, typer.Typer]) -> None:
    """Add ``antenna table`` and ``connectivity`` to the main app."""
    antenna = groups.get("antenna")
    if antenna is None:
        antenna = typer.Typer(help="Antenna gain models (ch. 6).", no_args_is_help=True)
        app.add_typer(antenna, name="antenna")
        groups["antenna"] = antenna
    antenna.command("table")(antenna_table)
    app.command("connectivity")(connectivity_cmd)
