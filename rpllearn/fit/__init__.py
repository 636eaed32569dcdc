"""Robot dynamics learned from recorded logs: `rpllearn fit-robot`.

The simulator's parameters (acceleration limits, wheel-speed saturation, command latency,
actuation and perception noise) are fitted to logged percepts and commands on the
simulator's own model (:mod:`rpllearn.fit.model`), with bootstrap uncertainties and a check
that the model fits at all (:mod:`rpllearn.fit.check`).
"""

from rpllearn.fit.logs import FitError, FitLogError, LogSet, read_logs
from rpllearn.fit.run import FitResult, ParameterFit, fit_logs, fit_robot, fitted_params

__all__ = [
    "FitError",
    "FitLogError",
    "FitResult",
    "LogSet",
    "ParameterFit",
    "fit_logs",
    "fit_robot",
    "fitted_params",
    "read_logs",
]
