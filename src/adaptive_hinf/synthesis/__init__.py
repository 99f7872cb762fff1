"""Synthesis: nominal H∞ state feedback (Step 1), variable gains of Theorem 1 (Step 2), and
certificates checked independently of the solver."""

from ._norms import hinf_norm as hinf_norm
from .certificate import certify_nominal as certify_nominal
from .certificate import certify_variable_gains as certify_variable_gains
from .certificate import corner_pairs as corner_pairs
from .certificate import relevant_coordinates as relevant_coordinates
from .closed_loop import ClosedLoopForm as ClosedLoopForm
from .closed_loop import closed_loop_matrices as closed_loop_matrices
from .closed_loop import closed_loop_signal_names as closed_loop_signal_names
from .closed_loop import closed_loop_statespace as closed_loop_statespace
from .margins import LoopMargins as LoopMargins
from .margins import MarginStatus as MarginStatus
from .margins import RobustnessSummary as RobustnessSummary
from .margins import UncertaintyMargin as UncertaintyMargin
from .margins import UncertaintyMarginOptions as UncertaintyMarginOptions
from .margins import WorstFrozenPair as WorstFrozenPair
from .margins import XPolicy as XPolicy
from .margins import loop_margins as loop_margins
from .margins import peak_frequency as peak_frequency
from .margins import robustness_summary as robustness_summary
from .margins import uncertainty_scale_margin as uncertainty_scale_margin
from .margins import worst_frozen_pair as worst_frozen_pair
from .nominal_lmi import NominalHinfOptions as NominalHinfOptions
from .nominal_lmi import nominal_hinf_lmi as nominal_hinf_lmi
from .nominal_riccati import hinf_riccati_solution as hinf_riccati_solution
from .nominal_riccati import nominal_hinf_riccati as nominal_hinf_riccati
from .regions import DampingCone as DampingCone
from .regions import DecayRate as DecayRate
from .regions import Disk as Disk
from .regions import PoleRegion as PoleRegion
from .result import DesignStatus as DesignStatus
from .result import NominalCertificate as NominalCertificate
from .result import NominalDesign as NominalDesign
from .result import VariableGainCertificate as VariableGainCertificate
from .result import VariableGainDesign as VariableGainDesign
from .variable_gain import VariableGainOptions as VariableGainOptions
from .variable_gain import VariableGainProblem as VariableGainProblem
from .variable_gain import evaluate_variable_gains as evaluate_variable_gains
from .variable_gain import robust_state_feedback as robust_state_feedback
from .variable_gain import variable_gain_synthesis as variable_gain_synthesis

__all__ = [
    "ClosedLoopForm",
    "DampingCone",
    "DecayRate",
    "DesignStatus",
    "Disk",
    "LoopMargins",
    "MarginStatus",
    "NominalCertificate",
    "NominalDesign",
    "NominalHinfOptions",
    "PoleRegion",
    "RobustnessSummary",
    "UncertaintyMargin",
    "UncertaintyMarginOptions",
    "VariableGainCertificate",
    "VariableGainDesign",
    "VariableGainOptions",
    "VariableGainProblem",
    "WorstFrozenPair",
    "XPolicy",
    "certify_nominal",
    "certify_variable_gains",
    "closed_loop_matrices",
    "closed_loop_signal_names",
    "closed_loop_statespace",
    "corner_pairs",
    "evaluate_variable_gains",
    "hinf_norm",
    "hinf_riccati_solution",
    "loop_margins",
    "nominal_hinf_lmi",
    "nominal_hinf_riccati",
    "peak_frequency",
    "relevant_coordinates",
    "robust_state_feedback",
    "robustness_summary",
    "uncertainty_scale_margin",
    "variable_gain_synthesis",
    "worst_frozen_pair",
]
