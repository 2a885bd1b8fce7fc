"""The planner registry: every planner behind one contract, chosen by name.

A planner is a :class:`PlannerEntry`: its parameters (:class:`Param`, declarative constraints
that feed both validation and the CLI's options and help), a cheap :meth:`~PlannerEntry.design`
(feasibility, predicted path length, the :class:`~skyloc.planning.plan.Guarantee`, and when
infeasible the failing constraint with suggestions as data), :meth:`~PlannerEntry.plan` returning
a :class:`~skyloc.planning.plan.Plan`, the independent checker of its guarantee, the JSON summary
of its plans, the protocol that localizes with it and the simulator of its missions, and tags
(``guaranteed``, ``secure``, ``needs_directional_antennas``, ``baseline``).

Every command, experiment, benchmark and the demo select planners through :func:`get_planner`;
:func:`skyloc.testing.check_planner` runs the contract checks on a registered planner (the test
suite on each). Entries are registered by the modules listed in :data:`ENTRY_MODULES`, imported on
first use (explicit discovery, no import side effects elsewhere), then by the modules another
package names in the entry point group :data:`ENTRY_POINT_GROUP` (``skyloc.planners``).

The registry is the application layer's (it binds a planner to its mission protocol, simulator and
CLI table, all above ``planning/``); :class:`Param`, :class:`Design` and :class:`CheckResult` are
the planning layer's data (:mod:`skyloc.planning.contract`; :class:`Param` is declared in
:mod:`skyloc._validate`, the lowest layer, and re-exported there), re-exported here.

Adding a planner: write ``plan_x(scenario, ...) -> Plan`` and a checker, then register a
``PlannerEntry(name="x", params=(...), plan=..., design=..., check=..., summary=...)`` in an
entry module (see :mod:`skyloc.workflows.catalog`) listed in :data:`ENTRY_MODULES` or named by an
entry point; the CLI gets ``skyloc plan x`` (and ``simulate x`` when the entry has a simulator)
with no further code.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from ..exceptions import InfeasibleError, ParameterError
from ..planning.contract import CheckResult, Design, Param
from ..planning.contract import no_check as _no_check
from ..planning.plan import Plan

__all__ = [
    "ENTRY_MODULES", "ENTRY_POINT_GROUP", "Param", "Design", "CheckResult", "PlannerEntry",
    "register_planner", "get_planner", "planner_names", "planner_origin", "planners", "lazy",
]

#: Modules whose import registers planners (explicit discovery).
ENTRY_MODULES: list[str] = ["skyloc.workflows.catalog", "skyloc.workflows.baselines"]
#: Entry point group through which another package registers planners: each entry point names a
#: module (whose import calls :func:`register_planner`), a :class:`PlannerEntry`, or a callable
#: returning one or several. Loaded after :data:`ENTRY_MODULES`, in entry-point name order.
ENTRY_POINT_GROUP = "skyloc.planners"


def lazy(module: str, name: str) -> Callable[..., Any]:
    """``module.name`` (absolute, or relative to ``skyloc.planning`` as before), imported on first call.

    Registering a planner must not import its mission code.
    """
    def call(*args: Any, **kwargs: Any) -> Any:
        return getattr(importlib.import_module(module, "skyloc.planning"), name)(*args, **kwargs)

    call.__name__ = call.__qualname__ = name
    return call


@dataclass(frozen=True)
class PlannerEntry:
    """One registered planner (see the module docstring).

    Callables take the scenario (:class:`~skyloc.scenario.Scenario`) and the planner's parameters
    as keywords, in SI units, already validated by :meth:`validate`.

    plan : ``(scenario, **params) -> Plan``
    design : ``(scenario, **params) -> Design`` (cheap)
    check : ``(plan, **options) -> CheckResult``, independent of the planner's own code
    summary : ``(plan) -> dict`` the JSON summary of ``skyloc plan NAME --json``
    simulate : ``(plan, nodes, scenario, seed, **sim_options) -> MissionResult`` or None
    localize : ``(plan, source, **sim_options) -> Localization`` (the protocol) or None
    sim_params : protocol options (e.g. OMNI's ``p_hat_err``)
    table : ``(summary) -> [(label, text), ...]`` the rows people read (default: a few summary keys)
    campaign_summary : ``(plan, results) -> dict`` planner-specific keys of ``simulate NAME --json``
        (and of ``compare``)
    campaign_failure : ``(plan, results) -> str | None`` why a campaign failed the planner's own stop
        rule (RF's step limit); ``simulate NAME`` writes its outputs, then exits 2 with it
    flight_skeleton : ``(design details) -> (scans_x, y_bottom, y_top, waypoints per scan, spacing)`` the
        scans of a scan planner's path rebuilt from its design alone, so ``plan auto`` predicts the flight
        time without building the plan (None: build it)
    flown : ``(plan, result) -> Plan`` the path a mission actually flew, when the planner adapts it in
        flight (RF stops early); None: the whole plan
    random_path : its path is random: ``compare`` and the experiments' campaigns plan a fresh one per
        mission, seeded by :func:`~skyloc.workflows.compare.path_seed` (tags it ``random-path``)
    iw_param : the parameter ``compare`` sets to the common I_w when it is not given (the range-based
        baselines' ``beacon_interval``: the ranging density of OMNI and DIR along the path); None: none
    hover_rule : ``() -> {"antenna_switches": n, "ranging_hovers": m}`` the hover rule its plans write
        into ``Plan.params`` (:func:`skyloc.field.route.hover_params`), so that ``plan auto`` times a
        design before its plan exists; None: no hover
    """

    name: str
    title: str = ""
    section: str = ""
    params: tuple[Param, ...] = ()
    plan: Callable[..., Plan] | None = None
    design: Callable[..., Design] | None = None
    check: Callable[..., CheckResult] = _no_check
    summary: Callable[[Plan], dict] | None = None
    simulate: Callable[..., Any] | None = None
    localize: Callable[..., Any] | None = None
    sim_params: tuple[Param, ...] = ()
    tags: frozenset[str] = frozenset()
    table: Callable[[Mapping[str, Any]], list[tuple[str, str]]] | None = None
    campaign_summary: Callable[..., dict] | None = None
    campaign_failure: Callable[..., str | None] | None = None
    flight_skeleton: Callable[[Mapping[str, Any]], tuple] | None = None
    flown: Callable[..., Plan] | None = None
    random_path: bool = False
    iw_param: str | None = None
    hover_rule: Callable[[], Mapping[str, int]] | None = None
    #: parameters of a small scenario for the contract test: (scenario kwargs, planner kwargs)
    example: Callable[[], tuple[Any, dict]] | None = None

    def __post_init__(self) -> None:
        if self.plan is None:
            raise TypeError(f"PlannerEntry {self.name!r} needs plan=(scenario, **params) -> Plan")
        if not self.title:  # a planner registered with its name only reads as its name
            object.__setattr__(self, "title", self.name)
        if self.random_path:  # the tag lists it; behaviour reads the field
            object.__setattr__(self, "tags", frozenset(self.tags) | {"random-path"})

    def _planner(self) -> Callable[..., Plan]:
        """``plan``, which :meth:`__post_init__` made sure is given."""
        if self.plan is None:   # never: __post_init__ refuses an entry without one
            raise TypeError(f"PlannerEntry {self.name!r} needs plan=(scenario, **params) -> Plan")
        return self.plan

    def simulator(self) -> Callable[..., Any]:
        """``simulate``; :class:`~skyloc.exceptions.ParameterError` for a planner without a mission protocol."""
        if self.simulate is None:
            raise ParameterError(f"The {self.name} planner has no mission protocol to simulate.")
        return self.simulate

    def param(self, name: str) -> Param:
        """The :class:`Param` (planner or protocol parameter) called ``name``; KeyError if none."""
        for p in (*self.params, *self.sim_params):
            if p.name == name:
                return p
        raise KeyError(name)

    def validate(self, params: Mapping[str, Any], sim: bool = False) -> dict[str, Any]:
        """Check every given parameter against its :class:`Param`; reject unknown names.

        Parameters
        ----------
        params : mapping
            Keyword -> value, in CLI units (e.g. degrees).
        sim : bool, default False
            Also accept the protocol's parameters (``sim_params``).

        Returns
        -------
        dict
            Every parameter of the planner, converted to SI units, defaults filled in.

        Raises
        ------
        ParameterError
            An unknown name (the message lists the valid ones) or a value outside its constraint.
        """
        known = {p.name: p for p in (*self.params, *(self.sim_params if sim else ()))}
        unknown = sorted(set(params) - set(known))
        if unknown:
            raise ParameterError(
                f"{self.name} takes no parameter {', '.join(map(repr, unknown))}; valid: {', '.join(known) or 'none'}.")
        out = {}
        for name, p in known.items():
            v = p.check(params.get(name, p.default))
            out[name] = p.to_si(v) if (p.to_si is not None and v is not None) else v
        return out

    def make_plan(self, scenario: Any, **params: Any) -> Plan:
        """Validate ``params`` (:meth:`validate`) and build the plan.

        Parameters
        ----------
        scenario : Scenario
            Area, radio and drone.
        **params
            The planner's parameters (``[p.name for p in entry.params]``).

        Returns
        -------
        Plan

        Raises
        ------
        ParameterError
            An unknown or invalid parameter.
        InfeasibleError
            The guarantee cannot be met (its ``constraint`` and ``suggestions`` say why and what
            would work).

        Examples
        --------
        >>> from skyloc import Area, Drone, Radio, Scenario
        >>> sc = Scenario(Area(500, 500), Radio(r=150), Drone(h=15))
        >>> plan = get_planner("omni").make_plan(sc, precision=0.3, i_w=2.0)
        >>> round(plan.length), round(plan.guarantee.d_min, 2)   # d_min of Table 4.1
        (8216, 19.29)
        """
        return self._planner()(scenario, **self.validate(params))

    def make_design(self, scenario: Any, **params: Any) -> Design:
        """Validate ``params`` and design; an infeasible request is a :class:`Design`, not an error.

        Parameters
        ----------
        scenario : Scenario
            Area, radio and drone.
        **params
            The planner's parameters.

        Returns
        -------
        Design

        Raises
        ------
        ParameterError
            An unknown or invalid parameter.

        Examples
        --------
        >>> from skyloc import Area, Drone, Radio, Scenario
        >>> sc = Scenario(Area(500, 500), Radio(r=150), Drone(h=15))
        >>> d = get_planner("omni").make_design(sc, precision=0.3, i_w=30.0)
        >>> d.feasible, d.constraint, d.suggestions
        (False, 'Eq. (4.2)', {'i_w': 14.92})
        """
        params = self.validate(params)
        try:
            if self.design is not None:
                return self.design(scenario, **params)
            plan = self._planner()(scenario, **params)
        except InfeasibleError as exc:
            return Design.infeasible(exc)
        return Design(True, plan.guarantee, plan.length)

    def plan_summary(self, plan: Plan) -> dict:
        """The JSON summary of a plan (waypoints included under ``waypoint_list``)."""
        base = {"algorithm": plan.algorithm, "h": plan.altitude, "path_length_m": plan.length,
                "waypoints": plan.n_waypoints, "n_waypoints": plan.n_waypoints, "guarantee": plan.guarantee.to_dict()}
        if self.summary is not None:
            base.update(self.summary(plan))
        return base

    def plan_rows(self, summary: Mapping[str, Any]) -> list[tuple[str, str]]:
        """The rows of the human-readable plan table."""
        if self.table is not None:
            return self.table(summary)
        rows = [("algorithm", str(summary.get("algorithm"))),
                ("path length", f"{summary['path_length_m'] / 1000:.2f} km"),
                ("waypoints", str(summary.get("n_waypoints")))]
        g = summary.get("guarantee") or {}
        rows.append(("guarantee", f"eps_L = {g['precision']:g} m" if "precision" in g else "none"))
        return rows

    def has(self, tag: str) -> bool:
        """Whether the entry carries ``tag`` (``"secure"``, ``"guaranteed"``, ...)."""
        return tag in self.tags


_REGISTRY: dict[str, PlannerEntry] = {}
_ORIGIN: dict[str, str] = {}
_loaded = False


def register_planner(entry: PlannerEntry) -> PlannerEntry:
    """Add ``entry`` to the registry (a name may be registered once).

    Parameters
    ----------
    entry : PlannerEntry
        The planner; its ``name`` becomes the key of :func:`get_planner`.

    Returns
    -------
    PlannerEntry
        ``entry`` (so that entry modules can write ``OMNI = register_planner(...)``).

    Raises
    ------
    ValueError
        Another entry is already registered under the same name (a programming error).
    """
    if entry.name in _REGISTRY and _REGISTRY[entry.name] is not entry:
        raise ValueError(f"planner {entry.name!r} registered twice")
    _REGISTRY[entry.name] = entry
    # the registering module, so that the order of the registry is ENTRY_MODULES' whatever was imported first
    _ORIGIN[entry.name] = sys._getframe(1).f_globals.get("__name__", "")
    return entry


def _load() -> None:
    global _loaded
    if _loaded:
        return
    _loaded = True
    for mod in ENTRY_MODULES:
        importlib.import_module(mod)
    _load_entry_points()
    rank = {m: i for i, m in enumerate(ENTRY_MODULES)}
    ordered = sorted(_REGISTRY.items(), key=lambda kv: rank.get(_ORIGIN.get(kv[0], ""), len(rank)))
    _REGISTRY.clear()
    _REGISTRY.update(ordered)  # sorted() is stable: a module's own order is kept


def _load_entry_points() -> None:
    """Register the planners other packages declare in the ``skyloc.planners`` entry point group."""
    from importlib.metadata import entry_points

    for ep in sorted(entry_points(group=ENTRY_POINT_GROUP), key=lambda e: e.name):
        obj = ep.load()  # a module registers on import; an entry or a factory is registered here
        if callable(obj) and not isinstance(obj, PlannerEntry):
            obj = obj()
        for entry in (obj if isinstance(obj, (list, tuple)) else [obj]):
            if isinstance(entry, PlannerEntry):
                register_planner(entry)
                _ORIGIN[entry.name] = ep.value.split(":")[0]


def planner_names(tag: str | None = None) -> list[str]:
    """Names of the registered planners (optionally only those with ``tag``), in registry order.

    Parameters
    ----------
    tag : str, optional
        Keep only the planners with this tag: ``"guaranteed"`` (a precision promise checked by an
        independent checker), ``"secure"`` (ch. 5), ``"needs_directional_antennas"`` (ch. 7),
        ``"baseline"`` (the comparison paths), ``"scan"``.

    Returns
    -------
    list of str
        The names :func:`get_planner` accepts.

    Examples
    --------
    >>> planner_names()[:5]
    ['omni', 'dir', 'localizer-bee', 'verifier-bee', 'precise-verifier-bee']
    >>> planner_names("secure")
    ['localizer-bee', 'verifier-bee', 'precise-verifier-bee']
    """
    _load()
    return [n for n, e in _REGISTRY.items() if tag is None or tag in e.tags]


def planner_origin(name: str) -> str:
    """The module that registered planner ``name`` (for a plugin, its entry point's module).

    Examples
    --------
    >>> planner_origin("omni")
    'skyloc.workflows.catalog'
    """
    _load()
    return _ORIGIN.get(name, "")


def planners(tag: str | None = None) -> list[PlannerEntry]:
    """The registered planners (optionally only those with ``tag``): see :func:`planner_names`."""
    return [get_planner(n) for n in planner_names(tag)]


def get_planner(name: str) -> PlannerEntry:
    """The planner registered as ``name``.

    Parameters
    ----------
    name : str
        A name of :func:`planner_names`, e.g. ``"omni"`` (ch. 4), ``"dir"`` (ch. 7),
        ``"precise-verifier-bee"`` (Sec. 5.7).

    Returns
    -------
    PlannerEntry
        With ``make_plan``, ``make_design``, the independent ``check``, the protocol ``localize``
        and the mission ``simulate`` of that planner.

    Raises
    ------
    ParameterError
        Unknown name (the message lists the known ones).

    Examples
    --------
    >>> from skyloc import Area, Drone, Radio, Scenario
    >>> entry = get_planner("dir")
    >>> entry.section, [p.name for p in entry.params][:2]
    ('ch. 7', ['precision', 'i_w'])
    >>> plan = entry.make_plan(Scenario(Area(500, 500), Radio(r=150), Drone(h=15)), precision=0.3, i_w=2.0)
    >>> entry.check(plan, samples=200).ok
    True
    """
    _load()
    try:
        return _REGISTRY[name]
    except KeyError:
        raise ParameterError(f"Unknown planner {name!r}; choose from {', '.join(_REGISTRY)}.") from None
