"""Robustness campaigns: many runs over θ(t), disturbances and references, on Dask.

Read a campaign file (:func:`load_campaign`), run it (:func:`run_campaign`, resumable),
search for the worst case (:func:`worst_case_search`) and load the results
(:func:`load_results`). See ``docs/campaigns.md``.
"""

from .chunk import METRIC_NAMES as METRIC_NAMES
from .chunk import ChunkResult as ChunkResult
from .chunk import compute_chunk as compute_chunk
from .chunk import run_scenario as run_scenario
from .controllers import ControllerCertificate as ControllerCertificate
from .controllers import ControllerSpec as ControllerSpec
from .controllers import build_law as build_law
from .controllers import certify_controller as certify_controller
from .design import CampaignDesign as CampaignDesign
from .families import FamilyMixture as FamilyMixture
from .families import SignalContext as SignalContext
from .families import draw_run_signals as draw_run_signals
from .families import run_generators as run_generators
from .progress import CampaignProgress as CampaignProgress
from .progress import NullProgress as NullProgress
from .progress import TextProgressBar as TextProgressBar
from .results import NUMERICALLY_UNSTABLE as NUMERICALLY_UNSTABLE
from .results import CampaignResults as CampaignResults
from .results import ControllerVerdict as ControllerVerdict
from .results import controller_verdict as controller_verdict
from .results import load_results as load_results
from .runner import CampaignOutcome as CampaignOutcome
from .runner import DaskExecutor as DaskExecutor
from .runner import InProcessExecutor as InProcessExecutor
from .runner import LazyExecutor as LazyExecutor
from .runner import PreparedOutput as PreparedOutput
from .runner import SchedulerUnavailableError as SchedulerUnavailableError
from .runner import connect_scheduler as connect_scheduler
from .runner import open_executor as open_executor
from .runner import prepare_output as prepare_output
from .runner import run_campaign as run_campaign
from .runner import run_worst_cases as run_worst_cases
from .spec import CampaignEstimate as CampaignEstimate
from .spec import CampaignSpec as CampaignSpec
from .spec import DesignSpec as DesignSpec
from .spec import WorstCaseSpec as WorstCaseSpec
from .spec import estimate_campaign as estimate_campaign
from .spec import load_campaign as load_campaign
from .spec import parse_campaign as parse_campaign
from .store import CampaignLockedError as CampaignLockedError
from .store import campaign_lock as campaign_lock
from .worst_case import WorstCaseResult as WorstCaseResult
from .worst_case import WorstCaseStatus as WorstCaseStatus
from .worst_case import worst_case_search as worst_case_search

__all__ = [
    "METRIC_NAMES",
    "NUMERICALLY_UNSTABLE",
    "CampaignDesign",
    "CampaignEstimate",
    "CampaignLockedError",
    "CampaignOutcome",
    "CampaignProgress",
    "CampaignResults",
    "CampaignSpec",
    "ChunkResult",
    "ControllerCertificate",
    "ControllerSpec",
    "ControllerVerdict",
    "DaskExecutor",
    "DesignSpec",
    "FamilyMixture",
    "InProcessExecutor",
    "LazyExecutor",
    "NullProgress",
    "PreparedOutput",
    "SchedulerUnavailableError",
    "SignalContext",
    "TextProgressBar",
    "WorstCaseResult",
    "WorstCaseSpec",
    "WorstCaseStatus",
    "build_law",
    "campaign_lock",
    "certify_controller",
    "compute_chunk",
    "connect_scheduler",
    "controller_verdict",
    "draw_run_signals",
    "estimate_campaign",
    "load_campaign",
    "load_results",
    "open_executor",
    "parse_campaign",
    "prepare_output",
    "run_campaign",
    "run_generators",
    "run_scenario",
    "run_worst_cases",
    "worst_case_search",
]
