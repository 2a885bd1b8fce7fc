"""Secure localization and verification with a drone (ch. 5).

Distance bounding (:mod:`.bounding`), verifiable multilateration (:mod:`.multilateration`),
verification missions and the independent path checkers (:mod:`.verification`), adversaries
(:mod:`.adversaries`) and attack campaigns (:mod:`.attack`). The planners live in
:mod:`skyloc.planning.bees`.
"""

from .attack import simulate_attacks
from .bounding import bounded_slant, delay_to_distance, ground_from_slant, ground_upper_bound
from .multilateration import SecureResult, certified_bound, verifiable_multilateration
from .verification import check_localizer_coverage, check_verification_path, verify_priors

__all__ = [
           "SecureResult",
           "bounded_slant",
           "certified_bound",
           "check_localizer_coverage",
           "check_verification_path",
           "delay_to_distance",
           "ground_from_slant",
           "ground_upper_bound",
           "simulate_attacks",
           "verifiable_multilateration",
           "verify_priors",
]
