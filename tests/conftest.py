"""Shared fixtures."""

from __future__ import annotations

import os

import numpy as np
import pytest

from adaptive_hinf import PerformanceWeights, UncertainAffineSystem

os.environ.setdefault("MPLBACKEND", "Agg")


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(12345)


@pytest.fixture(scope="session")
def paper_problem():
    from adaptive_hinf.models import augment_with_integrator
    from adaptive_hinf.plants import paper_yaw_ellipsoid, paper_yaw_system, paper_yaw_weights

    plant = paper_yaw_system()
    aug = augment_with_integrator(plant)
    weights = paper_yaw_weights().checked_for(aug)
    return aug, paper_yaw_ellipsoid(), weights


def _pc_hinf(A, B, C, D):
    """H∞ norm by python-control (the oracle), padding to a square system.

    python-control 0.10's slycot-free ``norm(sys, "inf")`` assumes as many inputs as
    outputs (it forms ``γ²I_p - DᵀD``); zero rows/columns leave the norm unchanged.
    """
    import control

    n, m = B.shape
    p = C.shape[0]
    q = max(m, p)
    Bp = np.hstack([B, np.zeros((n, q - m))])
    Cp = np.vstack([C, np.zeros((q - p, n))])
    Dp = np.zeros((q, q))
    Dp[:p, :m] = D
    return float(control.norm(control.ss(A, Bp, Cp, Dp), p="inf", tol=1e-10))


@pytest.fixture(scope="session")
def pc_hinf():
    return _pc_hinf


@pytest.fixture(scope="session")
def published_gains():
    from adaptive_hinf.plants import PAPER_GAINS

    K0 = np.array([PAPER_GAINS["K0"]])
    K = np.array(PAPER_GAINS["K"])[:, None, :]
    return K0, K


def _random_plant(rng: np.random.Generator, n: int, m: int, n_par: int,
                 scale: float = 0.3) -> UncertainAffineSystem:
    """Seeded random plant in companion form; uncertainty in the last row of A and in B."""
    A0 = np.diag(np.ones(n - 1), 1)
    A0[-1] = rng.uniform(-3, 1, n)
    B0 = np.zeros((n, m))
    B0[-1] = rng.uniform(1, 5, m)
    A = np.zeros((n_par, n, n))
    A[:, -1] = scale * rng.standard_normal((n_par, n))
    B = np.zeros((n_par, n, m))
    B[:, -1] = scale * B0[-1] * rng.uniform(-1, 1, (n_par, m))
    Bw0 = np.zeros((n, 1))
    Bw0[-1] = 1.0
    return UncertainAffineSystem(A0=A0, A=A, B0=B0, B=B, Bw0=Bw0, C1=np.eye(1, n))


def _weights_for(nbar: int, m: int) -> PerformanceWeights:
    return PerformanceWeights(np.vstack([np.eye(nbar), np.zeros((m, nbar))]),
                              np.vstack([np.zeros((nbar, m)), np.eye(m)]))


@pytest.fixture(scope="session")
def make_random_plant():
    return _random_plant


@pytest.fixture(scope="session")
def make_weights():
    return _weights_for


#: The bracket of :func:`published_bisection` (h₁ of the published gains is 12.6 ms,
#: docs/results.md, so its top is certified and the bisection solves two SDPs).
PUBLISHED_BISECTION = {"h_min": 0.005, "h_max": 0.01, "rtol": 0.5}


class ProgressRecorder:
    """A Progress (adaptive_hinf._progress) that records its calls."""

    def __init__(self) -> None:
        self.events: list[tuple[str, object]] = []

    def start(self, *, total: int, done: int, label: str) -> None:
        self.events.append(("start", total))

    def advance(self, runs: int) -> None:
        self.events.append(("advance", runs))

    def finish(self) -> None:
        self.events.append(("finish", None))


@pytest.fixture(scope="session")
def published_bisection():
    """``certify_max_sample_time`` of the published gains over PUBLISHED_BISECTION, once for
    the session (two sampled-data SDPs, the costliest part of the tests that only read it),
    with the progress events it reported: ``(design, bracket, certificate, events)``."""
    from adaptive_hinf.synthesis import certify_max_sample_time
    from adaptive_hinf.workflows import paper_design

    design = paper_design(gains="published")
    rec = ProgressRecorder()
    cert = certify_max_sample_time(design, **PUBLISHED_BISECTION, progress=rec)
    return design, dict(PUBLISHED_BISECTION), cert, tuple(rec.events)


#: The xdist group of the tests marked ``kernel``: they run on one worker, which compiles
#: the simulation kernel (about 55 s of CPU on an empty numba cache) once; the other workers
#: never compile it. A test that runs the kernel without the mark is still correct: it only
#: costs that worker a compile of its own when the cache is empty.
KERNEL_GROUP = "simulation-kernel"
#: Fixtures that run the kernel, computed once per worker (found by tracing the kernel's
#: callers through a fast-tier run): their users join the group too.
KERNEL_FIXTURES = frozenset({
    "reference_metrics",  # tests/hostile/conftest.py: the tiny campaign's metrics
    "small_local_results",  # tests/campaign/conftest.py: the small campaign
    "small_study",  # tests/margins/test_adaptive_study.py (and a namesake in workflows)
    "short_reproduction",  # tests/workflows/test_reproduce_options.py
})


def pytest_configure(config: pytest.Config) -> None:
    # `-n N` distributes with "load"; "loadgroup" is "load" that also honours xdist_group,
    # so it changes nothing but the placement of the grouped tests (an explicit --dist
    # other than load is left alone). A worker parses the command line again and would
    # not send its groups: the controller tells it through workerinput.
    if getattr(config.option, "dist", "no") == "load":
        config.option.dist = "loadgroup"
    if getattr(config, "workerinput", {}).get("adaptive_hinf_loadgroup"):
        config.option.loadgroup = True


@pytest.hookimpl(optionalhook=True)  # a pytest-xdist hook
def pytest_configure_node(node) -> None:
    node.workerinput["adaptive_hinf_loadgroup"] = node.config.option.dist == "loadgroup"


#: Costly fixtures (seconds to tens of seconds of SDPs each) whose users are spread over
#: modules or workers: each user joins the fixture's group, so it is computed on one worker
#: only. (Kernel users stay in the kernel's group: a test has one group.)
FIXTURE_GROUPS = {
    "published_bisection": "published-bisection",  # tests/conftest.py: two sampled SDPs
    "margins_three_ways": "margins",  # tests/margins/test_margins.py: the margins' bisections
}
#: Modules whose module-scoped fixtures are costly: their tests stay on one worker.
MODULE_GROUPS = frozenset({
    "tests/airframes/test_airframes.py",  # the airframes' Steps 1 and 2
    "tests/docs/test_api_reference.py",  # the API reference's inventory
    "tests/hostile/test_hinf_norm.py",  # H∞ norms over grids
})


def _group(item: pytest.Item) -> str | None:
    names = set(getattr(item, "fixturenames", ()))
    if item.get_closest_marker("kernel") is not None or KERNEL_FIXTURES & names:
        return KERNEL_GROUP
    for fixture, group in FIXTURE_GROUPS.items():
        if fixture in names:
            return group
    module = item.nodeid.split("::", 1)[0]
    return module if module in MODULE_GROUPS else None


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        group = _group(item)
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
