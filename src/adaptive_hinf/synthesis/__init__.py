"""Synthesis: nominal H∞ state feedback (Step 1), variable gains of Theorem 1 (Step 2), and
certificates checked independently of the solver."""

from ._norms import hinf_norm as hinf_norm
from .certificate import certify_nominal as certify_nominal
from .certificate import certify_variable_gains as certify_variable_gains
from .certificate import corner_pairs as corner_pairs
from .certificate import relevant_coordinates as relevant_coordinates
from .design_file import DeploymentOptions as DeploymentOptions
from .design_file import load_design as load_design
from .design_file import save_design as save_design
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
    "DampingCone",
    "DecayRate",
    "DeploymentOptions",
    "DesignStatus",
    "Disk",
    "NominalCertificate",
    "NominalDesign",
    "NominalHinfOptions",
    "PoleRegion",
    "VariableGainCertificate",
    "VariableGainDesign",
    "VariableGainOptions",
    "VariableGainProblem",
    "certify_nominal",
    "certify_variable_gains",
    "corner_pairs",
    "evaluate_variable_gains",
    "hinf_norm",
    "hinf_riccati_solution",
    "load_design",
    "nominal_hinf_lmi",
    "nominal_hinf_riccati",
    "relevant_coordinates",
    "robust_state_feedback",
    "save_design",
    "variable_gain_synthesis",
]
