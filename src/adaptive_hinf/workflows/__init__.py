"""End-to-end workflows that chain the library's steps (no plotting, no printing)."""

from .adaptive_study import AdaptiveStudy as AdaptiveStudy
from .adaptive_study import AdaptiveStudySettings as AdaptiveStudySettings
from .adaptive_study import UncertaintyStructure as UncertaintyStructure
from .adaptive_study import adaptive_study as adaptive_study
from .paper import PaperReproduction as PaperReproduction
from .paper import ReproductionSettings as ReproductionSettings
from .paper import ScenarioRun as ScenarioRun
from .paper import reproduce_paper as reproduce_paper
from .robustness import paper_designs as paper_designs
from .robustness import paper_robustness as paper_robustness

__all__ = [
    "AdaptiveStudy",
    "AdaptiveStudySettings",
    "PaperReproduction",
    "ReproductionSettings",
    "ScenarioRun",
    "UncertaintyStructure",
    "adaptive_study",
    "paper_designs",
    "paper_robustness",
    "reproduce_paper",
]
