"""Controllers: the adaptive law (17), the nominal fixed gain, a sampled implementation, and
anti-windup of the integral state for a limited actuator."""

from .adaptive_law import AdaptiveLaw as AdaptiveLaw
from .adaptive_law import evaluate_variable_gain_law as evaluate_variable_gain_law
from .anti_windup import AntiWindup as AntiWindup
from .anti_windup import AntiWindupMode as AntiWindupMode
from .base import LawArrays as LawArrays
from .base import StateFeedbackLaw as StateFeedbackLaw
from .fixed_gain import FixedGainLaw as FixedGainLaw
from .sampled import IntegralRule as IntegralRule
from .sampled import SampledController as SampledController

__all__ = [
    "AdaptiveLaw",
    "AntiWindup",
    "AntiWindupMode",
    "FixedGainLaw",
    "IntegralRule",
    "LawArrays",
    "SampledController",
    "StateFeedbackLaw",
    "evaluate_variable_gain_law",
]
