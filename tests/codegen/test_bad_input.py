"""export_c refuses what it cannot export, with a message that says what to do."""

from __future__ import annotations

import numpy as np
import pytest

from adaptive_hinf import NonFiniteError, ParameterError, export_c
from adaptive_hinf.control import FixedGainLaw, SampledController, StateFeedbackLaw


def _ctrl(laws):
    return SampledController(laws["paper_law"]("adaptive"), 0.01, C1=[[1.0, 0.0]])


def test_a_bare_law_is_refused_with_the_wrapping_hint(laws, tmp_path):
    with pytest.raises(ParameterError, match=r"needs a SampledController.*wrap it"):
        export_c(laws["paper_law"]("adaptive"), tmp_path)
    with pytest.raises(ParameterError, match="needs a SampledController; got str"):
        export_c("controller", tmp_path)  # type: ignore[arg-type]


class _OwnLaw(StateFeedbackLaw):
    n_states, n_inputs, n_params = 3, 1, 0

    def initial_memory(self):
        return np.zeros(0)

    def _evaluate(self, xbar, memory):
        return np.array([xbar.sum()]), memory


class _SubclassedFixedGain(FixedGainLaw):
    def _evaluate(self, xbar, memory):  # changes the maths: must not be exported
        return -super()._evaluate(xbar, memory)[0], memory


@pytest.mark.parametrize("law", [_OwnLaw(), _SubclassedFixedGain([[1.0, 2.0, 3.0]])])
def test_an_unsupported_law_lists_the_supported_ones(tmp_path, law):
    ctrl = SampledController(law, 0.01, C1=[[1.0, 0.0]])
    with pytest.raises(ParameterError, match=r"law classes only: AdaptiveLaw, FixedGainLaw"):
        export_c(ctrl, tmp_path)
    assert not any(tmp_path.iterdir())


class _BadTimeController(SampledController):
    """A controller whose sample time was corrupted after construction."""

    bad: float = 0.0

    @property
    def sample_time(self) -> float:
        return self.bad


@pytest.mark.parametrize(("value", "error"), [(0.0, ParameterError), (-0.01, ParameterError),
                                              (np.inf, NonFiniteError),
                                              (np.nan, NonFiniteError)])
def test_non_positive_or_non_finite_sample_time(laws, tmp_path, value, error):
    ctrl = _BadTimeController(laws["paper_law"]("fixed"), 0.01, C1=[[1.0, 0.0]])
    ctrl.bad = value
    with pytest.raises(error, match="sample_time"):
        export_c(ctrl, tmp_path)


@pytest.mark.parametrize(("name", "match"), [
    ("1abc", "C identifier"), ("my-ctrl", "C identifier"), ("", "C identifier"),
    ("_hidden", "C identifier"), ("yaw ctrl", "C identifier"), (42, "C identifier"),
    ("int", "keyword"), ("static", "keyword"), ("math", "shadow the standard header"),
    ("stdio", "shadow"), ("a" * 32, "at most 31"),
])
def test_names_that_are_not_usable_c_identifiers(laws, tmp_path, name, match):
    with pytest.raises(ParameterError, match=match):
        export_c(_ctrl(laws), tmp_path, name=name)


def test_unknown_precision(laws, tmp_path):
    with pytest.raises(ParameterError, match=r"precision must be one of \('double', 'float'\)"):
        export_c(_ctrl(laws), tmp_path, precision="half")  # type: ignore[arg-type]


def test_out_dir_that_is_a_file(laws, tmp_path):
    target = tmp_path / "file.txt"
    target.write_text("keep me")
    with pytest.raises(ParameterError, match="exists and is not a directory"):
        export_c(_ctrl(laws), target)
    assert target.read_text() == "keep me"


@pytest.mark.parametrize(("value", "error"), [(0.0, ParameterError), (-1.0, ParameterError),
                                              (np.nan, NonFiniteError)])
def test_bad_certified_interval(laws, tmp_path, value, error):
    with pytest.raises(error, match="certified_sample_time"):
        export_c(_ctrl(laws), tmp_path, certified_sample_time=value)


def test_a_constant_that_overflows_float(tmp_path):
    ctrl = SampledController(FixedGainLaw([[1e39, 0.0, 0.0]]), 0.01, C1=[[1.0, 0.0]])
    with pytest.raises(ParameterError, match=r"overflows float.*precision='double'"):
        export_c(ctrl, tmp_path, precision="float")
    export_c(ctrl, tmp_path)  # fine in double
