"""Set-membership identification with unknown-but-bounded noise (the paper's ref [15]).

Identifiers for ``y_k = φ_kᵀθ + v_k``, ``|v_k| <= γ_k``: the Fogel-Huang optimal bounding
ellipsoid (minimum volume or minimum trace), the Dasgupta-Huang selective update, and the
exact polytope by linear programming. The algorithms only: the yaw example's regression
(eq 22), experiment, CSV files and the chain from measurements to the paper's ``Σ`` live in
:mod:`adaptive_hinf.plants` (``yaw_regression``, ``yaw_excitation``, ``yaw_io``,
``yaw_uncertainty``).
"""

from ._base import OBEIdentifier as OBEIdentifier
from ._base import OBEOptions as OBEOptions
from ._dasgupta_huang import DasguptaHuangIdentifier as DasguptaHuangIdentifier
from ._dasgupta_huang import dasgupta_huang_lambda as dasgupta_huang_lambda
from ._exact_polytope import ExactPolytopeIdentifier as ExactPolytopeIdentifier
from ._exact_polytope import PolytopeResult as PolytopeResult
from ._fogel_huang import FogelHuangBackend as FogelHuangBackend
from ._fogel_huang import FogelHuangIdentifier as FogelHuangIdentifier
from ._fogel_huang import min_trace_lambda as min_trace_lambda
from ._fogel_huang import min_volume_lambda as min_volume_lambda
from ._result import IdentificationStatus as IdentificationStatus
from ._result import SampleStatus as SampleStatus
from ._result import SetMembershipResult as SetMembershipResult
from ._tightness import TightnessTable as TightnessTable
from ._tightness import tightness_benchmark as tightness_benchmark

__all__ = [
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
    "dasgupta_huang_lambda",
    "min_trace_lambda",
    "min_volume_lambda",
    "tightness_benchmark",
]
