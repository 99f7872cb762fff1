"""The seam of Step 2 (issue 20 item 4): methods and back-ends are registered, declare
what they support, and are dispatched without a branch on their names.

Oracles: a toy method that wraps the vertex method's cvxpy formulation must give the
vertex method's design on the cvxpy back-end bit for bit (the same cvxpy problem, the same
solver: deterministic), certified by the solver-independent certificate; a toy back-end
that wraps the Clarabel one must give the Clarabel design bit for bit. Unsupported
combinations are refused before any solve with a ParameterError.
"""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import ParameterError
from adaptive_hinf.plants import PAPER_GAINS
from adaptive_hinf.synthesis import (
    VariableGainOptions,
    VariableGainProblem,
    evaluate_variable_gains,
    variable_gain_synthesis,
)
from adaptive_hinf.synthesis._clarabel_solve import solve_clarabel
from adaptive_hinf.synthesis._method_base import SynthesisBackend, SynthesisMethod
from adaptive_hinf.synthesis._registry import (
    BACKENDS,
    METHODS,
    register_backend,
    register_method,
)
from adaptive_hinf.synthesis._vertex_method import VERTEX

#: The solvers' gap and feasibility tolerances are 1e-9; orderings between problems are
#: asserted to this relative slack.
GAMMA_RTOL = 1e-6
#: One solve per design (the minimum-γ co-design, without the least-gain stage), so that
#: the calls the toys record are one per design.
MIN = VariableGainOptions(suboptimality=0)


@pytest.fixture
def toy_method():
    calls = []

    def build(problem, ellipsoid, w, k0, kk):
        calls.append((k0 is None, kk is None))
        return VERTEX.formulations["cvxpy"](problem, ellipsoid, w, k0, kk)

    method = register_method(SynthesisMethod(
        name="toy-vertex", summary="a wrapper of the vertex method, cvxpy only",
        formulations={"cvxpy": build}))
    try:
        yield method, calls
    finally:
        METHODS.pop("toy-vertex")


@pytest.fixture
def toy_backend():
    calls = []

    def solve(problem, ellipsoid, w, k0, kk, gain):
        calls.append(problem.method)
        return solve_clarabel(problem, ellipsoid, w, k0, kk, gain)

    backend = register_backend(SynthesisBackend(name="toy-clarabel", formulation="conic",
                                                solve=solve))
    try:
        yield backend, calls
    finally:
        BACKENDS.pop("toy-clarabel")


def test_a_registered_method_is_dispatched_and_equals_what_it_wraps(paper_problem,
                                                                     toy_method):
    aug, ell, w = paper_problem
    _, calls = toy_method
    toy = variable_gain_synthesis(aug, ell, w, None, method="toy-vertex", backend="cvxpy",
                                  options=MIN)
    ref = variable_gain_synthesis(aug, ell, w, None, method="vertex", backend="cvxpy",
                                  options=MIN)
    assert calls == [(True, True)]
    assert toy.success, toy.message
    assert toy.info["method"] == "toy-vertex"
    assert toy.certificate.success and toy.certificate.n_pairs == 64
    assert toy.gamma == ref.gamma
    np.testing.assert_array_equal(toy.K, ref.K)
    np.testing.assert_array_equal(toy.K0, ref.K0)


def test_a_registered_method_refuses_what_it_does_not_declare(paper_problem, toy_method):
    aug, ell, w = paper_problem
    _, calls = toy_method
    with pytest.raises(ParameterError, match="no 'conic' formulation for backend='clarabel'"):
        VariableGainProblem(aug, method="toy-vertex")  # the default back-end is Clarabel
    with pytest.raises(ParameterError, match=r"does not implement.*vertices='polytope'"):
        VariableGainProblem(aug, method="toy-vertex", backend="cvxpy",
                            options=VariableGainOptions(vertices="polytope"))
    with pytest.raises(ParameterError, match="the toy-vertex method designs the variable"):
        VariableGainProblem(aug, method="toy-vertex", backend="cvxpy").solve(
            ell, w, None, K=np.zeros((aug.n_params, aug.n_inputs, aug.n_states)))
    assert calls == []  # refused before anything was built


def test_a_registered_backend_is_dispatched(paper_problem, toy_backend):
    aug, ell, w = paper_problem
    _, calls = toy_backend
    toy = variable_gain_synthesis(aug, ell, w, None, backend="toy-clarabel", options=MIN)
    ref = variable_gain_synthesis(aug, ell, w, None, options=MIN)
    assert calls == ["vertex"]
    assert toy.success and toy.gamma == ref.gamma
    np.testing.assert_array_equal(toy.K, ref.K)
    d = evaluate_variable_gains(aug, ell, w, ref.K0, ref.K, backend="toy-clarabel")
    assert d.success and len(calls) > 1 and set(calls) == {"vertex"}  # (and its retry)


@pytest.mark.parametrize("backend", ["clarabel", "cvxpy"])
def test_the_scaled_method_implements_the_polytope(paper_problem, backend):
    """Before the registry it solved on the box whatever ``vertices`` said. Now θ̂ runs over
    the polytope's vertices (θ still on the box): certified at the polytope's vertex pairs,
    no worse than the scaled method on the box (its θ̂ points lie inside the box), no
    better than the vertex method on the same polytope (the certificate's own LMIs)."""
    aug, ell, w = paper_problem
    k0 = [PAPER_GAINS["K0"]]  # the published K0 (a co-designed one is near-singular)
    poly = VariableGainOptions(vertices="polytope")
    scaled_poly = variable_gain_synthesis(aug, ell, w, k0, method="scaled",
                                          backend=backend, options=poly)
    scaled_box = variable_gain_synthesis(aug, ell, w, k0, method="scaled", backend=backend)
    vertex_poly = variable_gain_synthesis(aug, ell, w, k0, options=poly)
    assert scaled_poly.success and scaled_box.success and vertex_poly.success
    assert "polytope vertex pairs" in scaled_poly.message
    assert scaled_poly.certificate.n_pairs == vertex_poly.certificate.n_pairs
    assert scaled_poly.gamma_solver <= scaled_box.gamma_solver * (1 + GAMMA_RTOL)
    assert scaled_poly.gamma >= vertex_poly.gamma * (1 - GAMMA_RTOL)
    assert scaled_poly.n_lmis > scaled_box.n_lmis  # more θ̂ points than 2^k corners


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"method": "corners"}, r"method must be one of \('vertex', 'scaled'"),
    ({"backend": "mosek"}, r"backend must be one of \('clarabel', 'cvxpy'"),
])
def test_unknown_names_list_the_registered_ones(paper_problem, kwargs, match):
    with pytest.raises(ParameterError, match=match):
        VariableGainProblem(paper_problem[0], **kwargs)


def test_names_are_registered_once(toy_method):
    method, _ = toy_method
    with pytest.raises(ParameterError, match="is registered"):
        register_method(method)
    with pytest.raises(ParameterError, match="takes a SynthesisBackend"):
        register_backend(method)
