"""Experiments: one per thesis table or figure, run by :func:`run_experiment`."""

from .registry import Comparison, Experiment, Report, all_experiments, experiment, get
from .runner import RunContext, RunResult, run_experiment

__all__ = ["Comparison", "Experiment", "Report", "RunContext", "RunResult",
           "all_experiments", "experiment", "get", "run_experiment"]
