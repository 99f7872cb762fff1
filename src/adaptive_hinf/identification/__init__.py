"""Set-membership identification with unknown-but-bounded noise (the paper's ref [15]).

Identifiers for ``y_k = φ_kᵀθ + v_k``, ``|v_k| <= γ_k``: the Fogel-Huang optimal bounding
ellipsoid (minimum volume or minimum trace), the Dasgupta-Huang selective update, and the
exact polytope by linear programming. The yaw model's regression (eq 22), excitation and
simulation of an identification experiment, CSV loading, and the chain from measurements
to the ``Σ`` of the uncertain affine model (eqs 8-9).
"""

from ._base import OBEIdentifier as OBEIdentifier
from ._base import OBEOptions as OBEOptions
from ._dasgupta_huang import DasguptaHuangIdentifier as DasguptaHuangIdentifier
from ._dasgupta_huang import dasgupta_huang_lambda as dasgupta_huang_lambda
from ._exact_polytope import ExactPolytopeIdentifier as ExactPolytopeIdentifier
from ._exact_polytope import PolytopeResult as PolytopeResult
from ._excitation import YawExperiment as YawExperiment
from ._excitation import multisine as multisine
from ._excitation import prbs as prbs
from ._excitation import simulate_yaw as simulate_yaw
from ._excitation import yaw_equilibrium_angle as yaw_equilibrium_angle
from ._excitation import yaw_identification_experiment as yaw_identification_experiment
from ._fogel_huang import FogelHuangBackend as FogelHuangBackend
from ._fogel_huang import FogelHuangIdentifier as FogelHuangIdentifier
from ._fogel_huang import min_trace_lambda as min_trace_lambda
from ._fogel_huang import min_volume_lambda as min_volume_lambda
from ._io import load_yaw_csv as load_yaw_csv
from ._io import save_yaw_csv as save_yaw_csv
from ._result import IdentificationStatus as IdentificationStatus
from ._result import SampleStatus as SampleStatus
from ._result import SetMembershipResult as SetMembershipResult
from ._tightness import TightnessTable as TightnessTable
from ._tightness import tightness_benchmark as tightness_benchmark
from ._yaw_data import YawData as YawData
from ._yaw_regression import PAPER_YAW_K as PAPER_YAW_K
from ._yaw_regression import PAPER_YAW_OMEGA as PAPER_YAW_OMEGA
from ._yaw_regression import PAPER_YAW_TRIM as PAPER_YAW_TRIM
from ._yaw_regression import YawRegression as YawRegression
from ._yaw_regression import yaw_equation_error_bound as yaw_equation_error_bound
from ._yaw_regression import yaw_regression as yaw_regression
from ._yaw_uncertainty import YawUncertainty as YawUncertainty
from ._yaw_uncertainty import identify_yaw_uncertainty as identify_yaw_uncertainty
from ._yaw_uncertainty import yaw_uncertain_system as yaw_uncertain_system

__all__ = [
    "PAPER_YAW_K",
    "PAPER_YAW_OMEGA",
    "PAPER_YAW_TRIM",
    "DasguptaHuangIdentifier",
    "ExactPolytopeIdentifier",
    "FogelHuangBackend",
    "FogelHuangIdentifier",
    "IdentificationStatus",
    "OBEIdentifier",
    "OBEOptions",
    "PolytopeResult",
    "SampleStatus",
    "SetMembershipResult",
    "TightnessTable",
    "YawData",
    "YawExperiment",
    "YawRegression",
    "YawUncertainty",
    "dasgupta_huang_lambda",
    "identify_yaw_uncertainty",
    "load_yaw_csv",
    "min_trace_lambda",
    "min_volume_lambda",
    "multisine",
    "prbs",
    "save_yaw_csv",
    "simulate_yaw",
    "tightness_benchmark",
    "yaw_equation_error_bound",
    "yaw_equilibrium_angle",
    "yaw_identification_experiment",
    "yaw_regression",
    "yaw_uncertain_system",
]
