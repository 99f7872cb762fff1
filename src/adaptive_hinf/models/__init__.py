"""Uncertain affine models, parameter sets and integral augmentation."""

from .augmentation import AugmentedSystem as AugmentedSystem
from .augmentation import PerformanceWeights as PerformanceWeights
from .augmentation import augment_with_integrator as augment_with_integrator
from .parameter_ranges import RangeModel as RangeModel
from .parameter_ranges import affine_model_from_ranges as affine_model_from_ranges
from .parameter_sets import Box as Box
from .parameter_sets import Ellipsoid as Ellipsoid
from .parameter_sets import VertexSet as VertexSet
from .uncertain_system import UncertainAffineSystem as UncertainAffineSystem

__all__ = [
    "AugmentedSystem",
    "Box",
    "Ellipsoid",
    "PerformanceWeights",
    "RangeModel",
    "UncertainAffineSystem",
    "VertexSet",
    "affine_model_from_ranges",
    "augment_with_integrator",
]
