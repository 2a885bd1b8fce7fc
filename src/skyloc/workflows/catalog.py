"""Registry entries of the thesis's planners: OMNI (ch. 4), DIR (ch. 7), the three bees (ch. 5).

Each entry wires a planner's functions (imported lazily, so that listing the planners, e.g. for
``skyloc --help``, stays cheap) to the contract of :mod:`skyloc.workflows.registry`, and owns the
JSON summary of its plans (the keys ``skyloc plan NAME --json`` publishes).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from ..planning.contract import CheckResult, Design, Param
from ..planning.frames import canonical
from ..planning.params import (
    BETA_MIN_DEG,
    FIELD,
    HOME,
    IW,
    PRECISION,
    PRECISION_FACTOR,
    PRIOR_PRECISION,
    SCAN_DIRECTION,
    SEED,
    TSP,
)
from ..planning.plan import Plan
from .registry import PlannerEntry, lazy, register_planner

__all__ = ["omni_summary", "dir_summary", "bee_summary", "parse_home"]


# ---------------------------------------------------------------------------------------------
# OMNI (ch. 4)
# ---------------------------------------------------------------------------------------------

def _omni_plan(scenario, precision: float, i_w: float, scan_direction: str = "auto", field=None) -> Plan:
    from ..planning.fields import plan_over_field
    from ..planning.omni import plan_omni

    return plan_over_field(lambda sc: plan_omni(sc, precision, i_w), scenario, field, scan_direction)


def _omni_design(scenario, precision: float, i_w: float, scan_direction: str = "auto", field=None) -> Design:
    from ..planning.fields import design_over_field
    from ..planning.omni import omni_design, plan_omni

    d, length = design_over_field(lambda sc: omni_design(sc, precision, i_w), lambda sc: plan_omni(sc, precision, i_w),
                                  scenario, field, scan_direction)
    if d is None:
        d = omni_design(scenario, precision, i_w)
        return Design(True, _covers(d.guarantee, field), length, details=d.to_dict())
    return Design(True, d.guarantee, length, details=d.to_dict(), n_waypoints=d.n_scans * d.waypoints_per_scan)


def _covers(g, field):
    from dataclasses import replace

    return replace(g, covers="polygon") if field is not None else g


def omni_summary(plan: Plan) -> dict[str, Any]:
    """JSON summary of an OMNI plan: d_min, d_max, inter_scan, f_x, f_y, scan_length, scans, ... (Sec. 4.3.1)."""
    from ..planning.omni import design_from_plan

    cp = canonical(plan)
    d = design_from_plan(cp).to_dict()
    d.pop("waypoints")
    d["n_waypoints"] = plan.n_waypoints
    d["scans"] = len(set(np.asarray(plan.scan).tolist()))  # distinct scans (np.unique loads numpy.ma: start-up)
    d["scans_x"] = sorted({float(x) for x in np.round(cp.waypoints[:, 0], 9)})
    d["path_length_m"] = plan.length
    d["start"] = [float(v) for v in plan.polyline[0]]
    d["algorithm"] = "omni"
    d.update(_field_summary(plan))
    return d


def _field_summary(plan: Plan) -> dict[str, Any]:
    """Scan direction, field area and the saving against its bounding rectangle (field plans)."""
    p = plan.params
    out: dict[str, Any] = {"scan_direction": p.get("scan_direction", "y")}
    if "transform" in p:
        out["scan_heading_deg"] = math.degrees(p["transform"]["angle_rad"] + math.pi / 2) % 180.0
    if "field" in p:
        out["field_area_m2"] = p["field"].get("area_m2")
        box = p.get("bounding_rectangle_length_m")
        out["bounding_rectangle_length_m"] = box
        out["saving_vs_bounding_rectangle"] = (1.0 - plan.length / box) if box else None
    return out


#: The assumption under the OMNI / DIR guarantees (Eqs. 3.7, 3.9, as in the thesis): docs/decisions/localize.md, Sec. 7.
GROUND_ANTENNAS = ("guarantee assumes", "node antennas on the ground (raised ones: skyloc localize --node-height-max)")


def _omni_table(s: Mapping[str, Any]) -> list[tuple[str, str]]:
    return [("precision eps_L", f"{s['precision']:g} m"), ("d_min (Eq. 4.4)", f"{s['d_min']:.2f} m"),
            ("d_max (Eq. 4.1)", f"{s['d_max']:.2f} m"), ("beta_min (Eq. 4.3)", f"{s['beta_min_deg']:.2f} deg"),
            ("inter-scan H", f"{s['inter_scan']:.2f} m"), ("F_x", f"{s['f_x']:.2f} m"), ("F_y", f"{s['f_y']:.2f} m"),
            ("scan length L", f"{s['scan_length']:g} m"), ("scans", str(s["scans"])),
            ("waypoints", str(s["n_waypoints"])), ("path length", f"{s['path_length_m'] / 1000:.2f} km"),
            GROUND_ANTENNAS]


def _omni_skeleton(details) -> tuple[np.ndarray, float, float, int, float]:
    """OMNI's scans from its design (Sec. 4.3.1): at scans_x, from -F_y up the scan length, I_w apart."""
    xs = np.asarray(details["scans_x"], float)
    y0 = -float(details["f_y"])
    return xs, y0, y0 + float(details["scan_length"]), int(details["waypoints_per_scan"]), float(details["i_w"])


OMNI = register_planner(PlannerEntry(
    name="omni", title="OMNI: precision-guaranteed path, omnidirectional antenna", section="ch. 4",
    params=(PRECISION, IW, SCAN_DIRECTION, FIELD), plan=_omni_plan, design=_omni_design,
    check=lazy("skyloc.planning.coverage", "check_omni_plan"),
    summary=omni_summary,
    simulate=lazy("skyloc.mission.omni", "simulate_omni"),
    localize=lazy("skyloc.mission.omni", "localize_omni"), table=_omni_table, flight_skeleton=_omni_skeleton,
    hover_rule=lazy("skyloc.planning.omni", "hover_rule"),
    sim_params=(
        Param("p_hat_err", "--p-hat-err", float, 0.0,
              "Extra error (m) injected in each rough estimate, uniform per coordinate (Fig. 7.14).", "m", ge=0),
        Param("alias_retry", "--alias-retry", bool, False,
              "If a node's ranging waypoints fail, retry once with those of the mirror of its rough estimate "
              "(not in the thesis; docs/decisions/ch4.md)."),
        Param("recover", "--recover", bool, True,
              "Re-localize nodes whose protocol failed or chose a wrong diamond, from the distances the drone "
              "stored (default; --no-recover runs the thesis's protocol as printed)."),
    ),
    tags=frozenset({"guaranteed", "scan"}),
    example=lambda: (dict(area=(200.0, 150.0), h=15.0, r=150.0), dict(precision=0.6, i_w=5.0)),
))


# ---------------------------------------------------------------------------------------------
# DIR (ch. 7)
# ---------------------------------------------------------------------------------------------

def _dir_plan(scenario, precision: float, i_w: float, scan_direction: str = "auto", field=None) -> Plan:
    from ..planning.dir import plan_dir
    from ..planning.fields import plan_over_field

    return plan_over_field(lambda sc: plan_dir(sc, precision, i_w), scenario, field, scan_direction)


def _dir_design(scenario, precision: float, i_w: float, scan_direction: str = "auto", field=None) -> Design:
    from ..planning.dir import dir_design, plan_dir
    from ..planning.fields import design_over_field

    def design(sc):
        d = dir_design(sc, precision, i_w)
        if d.short_area:  # the numerical Theorem 6 check needs the plan (it raises when it fails)
            plan_dir(sc, precision, i_w)
        return d

    d, length = design_over_field(design, lambda sc: plan_dir(sc, precision, i_w), scenario, field, scan_direction)
    if d is None:
        d = dir_design(scenario, precision, i_w)
        return Design(True, _covers(d.guarantee, field), length, details=d.to_dict())
    return Design(True, d.guarantee, length, details=d.to_dict(),
                  n_waypoints=d.n_scans * (round(d.qy / d.wp_spacing) + 1))


def dir_summary(plan: Plan) -> dict[str, Any]:
    """JSON summary of a DIR plan: the keys of OMNI's plus ``theta_deg``.

    OMNI's keys are d_min, d_max, inter_scan, scans, ...; ``theta_deg`` is the half beamwidth of
    Eq. (7.1).
    """
    g, p = plan.guarantee, plan.params
    if g.beta_min is None:
        raise TypeError(f"dir_summary: a {plan.algorithm!r} plan whose guarantee has no beta_min is not a DIR plan")
    qx, qy = p["area"]
    scans_x = sorted({float(x) for x in np.round(canonical(plan).waypoints[:, 0], 9)})
    return {
        "precision": g.precision, "h": plan.altitude, "r": p["r"], "eps_s": p["eps_s"], "i_w": p["i_w"],
        "qx": qx, "qy": qy, "d_min": g.d_min, "d_max": g.d_max,
        "beta_min": g.beta_min, "beta_min_deg": math.degrees(g.beta_min),
        "theta": g["theta"], "theta_deg": math.degrees(g["theta"]),
        "inter_scan": p["inter_scan"], "stripe_max": p["stripe_max"], "f_x": p["f_x"], "scan_length": qy,
        "scans": len(scans_x), "scans_x": scans_x,
        "waypoints_per_scan": int(plan.n_waypoints // max(len(scans_x), 1)),
        "wp_spacing": p["wp_spacing"], "n_waypoints": plan.n_waypoints,
        "start": [float(v) for v in plan.polyline[0]], "path_length_m": plan.length,
        "gamma_d": p.get("gamma_d", 0.0), "gamma_h": p.get("gamma_h", 0.0), "algorithm": "dir",
        **_field_summary(plan),
    }


def _dir_table(s: Mapping[str, Any]) -> list[tuple[str, str]]:
    return [("precision eps_L", f"{s['precision']:g} m"), ("d_min (Eq. 7.2)", f"{s['d_min']:.2f} m"),
            ("d_max (Eq. 4.1)", f"{s['d_max']:.2f} m"), ("theta (Eq. 7.1)", f"{s['theta_deg']:.2f} deg"),
            ("beta_min (Theorem 7)", f"{s['beta_min_deg']:.2f} deg"), ("inter-scan H", f"{s['inter_scan']:.2f} m"),
            ("F_x", f"{s['f_x']:.2f} m"), ("scans", str(s["scans"])), ("waypoints", str(s["n_waypoints"])),
            ("path length", f"{s['path_length_m'] / 1000:.2f} km"), GROUND_ANTENNAS]


def dir_campaign_summary(plan: Plan, results: list) -> dict[str, Any]:
    """DIR's keys of ``simulate dir --json``: theta_deg and per-node protocol counts (Algorithms 2-3)."""
    out: dict[str, Any] = {"theta_deg": math.degrees(plan.guarantee["theta"])}
    if results and "path_distance" in results[0].extra:
        pd_ = np.concatenate([r.extra["path_distance"] for r in results])
        out["mean_path_distance_at_localization_m"] = float(np.nanmean(pd_)) if np.isfinite(pd_).any() else None
        out["collinear_fraction"] = float(np.mean(np.concatenate([r.extra["collinear_waypoints"] for r in results])))
        out["beacons_heard_per_node"] = float(np.mean(np.concatenate([r.extra["beacons_heard"] for r in results])))
    return out


def _dir_skeleton(details) -> tuple[np.ndarray, float, float, int, float]:
    """DIR's scans from its design (Sec. 7.3.1): at scan_x, over Q_y, a waypoint every wp_spacing."""
    xs = np.asarray(details["scan_x"], float)
    qy = float(details["qy"])
    n_int = int(round(qy / float(details["wp_spacing"])))
    return xs, 0.0, qy, n_int + 1, float(details["wp_spacing"])


DIR = register_planner(PlannerEntry(
    name="dir", title="DIR: precision-guaranteed path, six directional antennas", section="ch. 7",
    params=(PRECISION, IW, SCAN_DIRECTION, FIELD), plan=_dir_plan, design=_dir_design,
    check=lazy("skyloc.planning.coverage", "check_dir_plan"),
    summary=dir_summary,
    simulate=lazy("skyloc.mission.dir", "simulate_dir"),
    localize=lazy("skyloc.mission.dir", "localize_dir"), table=_dir_table, campaign_summary=dir_campaign_summary,
    flight_skeleton=_dir_skeleton, hover_rule=lazy("skyloc.planning.dir", "hover_rule"),
    tags=frozenset({"guaranteed", "scan", "needs_directional_antennas"}),
    example=lambda: (dict(area=(200.0, 150.0), h=15.0, r=150.0), dict(precision=0.6, i_w=5.0)),
))


# ---------------------------------------------------------------------------------------------
# LocalizerBee, VerifierBee, PreciseVerifierBee (ch. 5)
# ---------------------------------------------------------------------------------------------

def parse_home(text: str | tuple | None) -> tuple[float, float] | None:
    """``"X,Y"`` (metres) into a point; :class:`ParameterError` names ``--home`` otherwise."""
    from ..exceptions import ParameterError

    if text is None or isinstance(text, tuple):
        return text
    try:
        x, y = (float(v) for v in str(text).split(","))
    except ValueError:
        raise ParameterError(f"--home {text!r} is not of the form X,Y in metres, e.g. 0,0.") from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise ParameterError(f"--home {text!r} must be finite.")
    return x, y


def bee_summary(plan: Plan) -> dict[str, Any]:
    """JSON summary of a bee plan (the keys of ``skyloc secure plan NAME --json`` but the check's).

    algorithm, path_length_m, n_waypoints, solve_seconds, tsp; LocalizerBee's grid (t_x, t_y, l_max)
    or a verification's nodes, r_tol, d_max (and PreciseVerifierBee's d_min, beta_min_deg, eps_L,
    eps_L_basis); home.
    """
    g, prm = plan.guarantee, plan.params
    out = {"algorithm": plan.algorithm, "path_length_m": plan.length, "n_waypoints": plan.n_waypoints,
           "solve_seconds": prm.get("solve_seconds"), "tsp": prm.get("tsp")}
    if "priors" not in prm:  # LocalizerBee covers Q with its triangle grid
        out.update({"t_x": prm["t_x"], "t_y": prm["t_y"], "l_max": g["l_max"]})
    else:
        out.update({"nodes": len(prm["priors"]), "r_tol": g["r_tol"], "d_max": g["d_max"]})
        if "d_min" in g:
            out.update({"d_min": g["d_min"], "beta_min_deg": g["beta_min_deg"], "eps_L": g["eps_L"],
                        "eps_L_basis": g.get("basis", "")})
    out["home"] = list(prm.get("home", (0.0, 0.0)))
    return out


def _bee_check(plan: Plan, samples: int = 41, **_: Any) -> CheckResult:
    from ..secure.verification import check_localizer_coverage, check_verification_path

    g, prm = plan.guarantee, plan.params
    if plan.algorithm == "localizer-bee":
        chk = check_localizer_coverage(plan.waypoints, prm["area"][0], prm["area"][1], prm["r"], plan.altitude,
                                       samples=samples)
        fails = tuple(tuple(p) for p in chk["uncovered"])
        return CheckResult(bool(chk["ok"]), samples * samples, fails,
                           constraint="every point of Q in a verifiable triangle (Sec. 5.5)")
    bmin = g.get("beta_min_deg")
    chk = check_verification_path(plan.waypoints, prm["priors"], prm["r"], plan.altitude, g["r_tol"],
                                  g.get("d_min", 0.0) or 0.0, math.radians(bmin) if bmin else 0.0)
    return CheckResult(bool(chk["ok"]), len(prm["priors"]), tuple(chk["failures"]),
                       constraint="a verifiable triangle around every tolerance circle (Secs. 5.6-5.7)",
                       details={"reasons": sorted(set(chk["reasons"]))})


def _localizer(scenario, tsp=None, seed=0) -> Plan:
    from ..planning.bees import plan_localizer_bee

    return plan_localizer_bee(scenario.area, scenario.radio.r, scenario.drone.h, **_tsp(tsp), seed=seed)


def _tsp(tsp) -> dict:
    return {} if tsp is None else {"tsp": tsp}


def _priors(scenario, priors, seed):
    from ..scenario import deploy_uniform

    if priors is None:
        return deploy_uniform(scenario.area, 50, seed)
    return np.asarray(priors, float)


def _verifier(scenario, priors=None, eps_p=1.0, home="0,0", tsp=None, seed=0) -> Plan:
    from ..planning.bees import plan_verifier_bee

    return plan_verifier_bee(_priors(scenario, priors, seed), scenario.radio.r, scenario.drone.h, eps_p,
                             home=parse_home(home), **_tsp(tsp), seed=seed, eps_s=scenario.radio.eps_s)


def _precise(scenario, priors=None, eps_p=1.0, precision_factor=5.0, beta_min=None, home="0,0", tsp=None,
             seed=0) -> Plan:
    from ..planning.bees import plan_precise_verifier_bee

    eps_s = scenario.radio.eps_s
    return plan_precise_verifier_bee(_priors(scenario, priors, seed), scenario.radio.r, scenario.drone.h, eps_p,
                                     eps_s=eps_s, eps_l=precision_factor * eps_s, beta_min=beta_min,
                                     home=parse_home(home), **_tsp(tsp), seed=seed)


PRIORS = Param("priors", "--nodes-file", object, None, "Prior positions (CSV x,y per line); random when omitted.")
_BEE_TAGS = frozenset({"secure"})

LOCALIZER_BEE = register_planner(PlannerEntry(
    name="localizer-bee", title="LocalizerBee: verifiable triangles covering Q", section="Sec. 5.5",
    params=(TSP, SEED), plan=_localizer, check=_bee_check, summary=bee_summary, tags=_BEE_TAGS,
    example=lambda: (dict(area=(300.0, 200.0), h=30.0, r=100.0), {}),
))
VERIFIER_BEE = register_planner(PlannerEntry(
    name="verifier-bee", title="VerifierBee: shortest path verifying prior positions", section="Sec. 5.6",
    params=(PRIORS, PRIOR_PRECISION, HOME, TSP, SEED), plan=_verifier, check=_bee_check, summary=bee_summary,
    tags=_BEE_TAGS,
    example=lambda: (dict(area=(400.0, 400.0), h=30.0, r=150.0),
                     dict(priors=[[100.0, 100.0], [300.0, 250.0], [120.0, 330.0]], eps_p=1.0)),
))
PRECISE_VERIFIER_BEE = register_planner(PlannerEntry(
    name="precise-verifier-bee", title="PreciseVerifierBee: verification with a precision guarantee",
    section="Sec. 5.7",
    params=(PRIORS, PRIOR_PRECISION, PRECISION_FACTOR, BETA_MIN_DEG, HOME, TSP, SEED), plan=_precise,
    check=_bee_check, summary=bee_summary, tags=_BEE_TAGS | {"guaranteed"},
    example=lambda: (dict(area=(400.0, 400.0), h=30.0, r=150.0),
                     dict(priors=[[100.0, 100.0], [300.0, 250.0], [120.0, 330.0]], eps_p=1.0)),
))
