"""Closed-loop simulation: plants, signals, fixed-step integrators, scenarios and metrics.

The paper's scenario and the actuator-saturation study live in :mod:`adaptive_hinf.workflows`.
"""

from .batch import BatchMetrics as BatchMetrics
from .batch import BatchSimulationResult as BatchSimulationResult
from .batch import ParameterPaths as ParameterPaths
from .batch import simulate_batch as simulate_batch
from .fast import simulate_linear_fast as simulate_linear_fast
from .integrators import RK4 as RK4
from .integrators import Euler as Euler
from .integrators import FixedStepIntegrator as FixedStepIntegrator
from .integrators import Heun as Heun
from .metrics import TrackingMetrics as TrackingMetrics
from .metrics import tracking_metrics as tracking_metrics
from .plant import LinearUncertainPlant as LinearUncertainPlant
from .plant import NonlinearPlant as NonlinearPlant
from .plant import PlantModel as PlantModel
from .scenario import Scenario as Scenario
from .signals import Signal as Signal
from .signals import as_signal as as_signal
from .signals import ellipsoid_trajectory as ellipsoid_trajectory
from .signals import pulse_signal as pulse_signal
from .signals import step_signal as step_signal
from .simulator import ControllerUpdate as ControllerUpdate
from .simulator import SimulationOptions as SimulationOptions
from .simulator import SimulationResult as SimulationResult
from .simulator import SimulationStatus as SimulationStatus
from .simulator import simulate as simulate

__all__ = [
    "RK4",
    "BatchMetrics",
    "BatchSimulationResult",
    "ControllerUpdate",
    "Euler",
    "FixedStepIntegrator",
    "Heun",
    "LinearUncertainPlant",
    "NonlinearPlant",
    "ParameterPaths",
    "PlantModel",
    "Scenario",
    "Signal",
    "SimulationOptions",
    "SimulationResult",
    "SimulationStatus",
    "TrackingMetrics",
    "as_signal",
    "ellipsoid_trajectory",
    "pulse_signal",
    "simulate",
    "simulate_batch",
    "simulate_linear_fast",
    "step_signal",
]
