"""Uncertain affine models, parameter sets and integral augmentation."""

from .augmentation import AugmentedSystem as AugmentedSystem
from .augmentation import PerformanceWeights as PerformanceWeights
from .augmentation import augment_with_integrator as augment_with_integrator
from .parameter_sets import Box as Box
from .parameter_sets import Ellipsoid as Ellipsoid
from .parameter_sets import VertexSet as VertexSet
from .uncertain_system import UncertainAffineSystem as UncertainAffineSystem

__all__ = [
    "AugmentedSystem",
    "Box",
    "Ellipsoid",
    "PerformanceWeights",
    "UncertainAffineSystem",
    "VertexSet",
    "augment_with_integrator",
]
