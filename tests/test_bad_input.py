"""Bad input raises a TransverseError subclass whose message names the offending value."""

import numpy as np
import pytest

import transverse as tv
from transverse.functions.chain import ChainTransverseFunction


@pytest.mark.parametrize("n", [2, 0, -1, 3.5, True])
def test_chain_dimension_below_3_or_not_an_integer(n):
    with pytest.raises(tv.DimensionError, match=str(n)):
        tv.ChainSystem(n)
    with pytest.raises(tv.DimensionError, match=str(n)):
        tv.chain_transverse_function(n)


@pytest.mark.parametrize("eps", [0.0, -0.1, float("nan"), float("inf"), "big"])
def test_eps_must_be_positive(eps):
    with pytest.raises(tv.ParameterError, match="eps"):
        tv.chain_transverse_function(3, eps=eps)


@pytest.mark.parametrize("K", [1.0, 0.0, [[-1, 0, 0], [0, 0.5, 0], [0, 0, -1]],
                               [[0, 1, 0], [-1, 0, 0], [0, 0, -1]]])
def test_K_not_hurwitz(K):
    with pytest.raises(tv.NotHurwitzError, match="not Hurwitz"):
        tv.ChainLaw(tv.chain_transverse_function(3), K)


def test_K_wrong_shape():
    with pytest.raises(tv.ShapeError, match="K"):
        tv.ChainLaw(tv.chain_transverse_function(3), -np.eye(4))


def test_wrong_trailing_shapes():
    law = tv.ChainLaw(tv.chain_transverse_function(3), -1.0)
    with pytest.raises(tv.ShapeError, match=r"state x .*\(5, 4\)"):
        law(0.0, np.zeros((5, 4)), np.zeros((5, 1)))
    with pytest.raises(tv.ShapeError, match="alpha"):
        law(0.0, np.zeros((5, 3)), np.zeros((5, 2)))
    with pytest.raises(tv.ShapeError, match="alpha"):
        tv.chain_transverse_function(4).value(np.zeros(3))
    with pytest.raises(tv.ShapeError, match="state x"):
        tv.ChainSystem(3).G(np.zeros(2))


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_state_or_angle(bad):
    law = tv.ChainLaw(tv.chain_transverse_function(3), -1.0)
    x = np.zeros((4, 3))
    x[2, 1] = bad
    with pytest.raises(tv.NonFiniteError, match=r"state x contains .* at index \(2, 1\)"):
        law(0.0, x, np.zeros((4, 1)))
    with pytest.raises(tv.NonFiniteError, match="alpha"):
        law(0.0, np.zeros(3), np.array([bad]))


def test_a_function_whose_certificate_fails_is_refused_by_every_law():
    broken = ChainTransverseFunction([0.5, 0.0])
    with pytest.raises(tv.NotTransverseError, match="not transverse"):
        tv.ChainLaw(broken, -1.0)
    with pytest.raises(tv.NotTransverseError):
        tv.TransverseLaw(tv.ChainSystem(4), broken)
    with pytest.raises(tv.NotTransverseError):
        tv.SaturatedLaw(tv.ChainSystem(4), broken)


def test_mu_of_the_wrong_length_and_bad_gains():
    with pytest.raises(tv.ShapeError, match="n-2 = 2"):
        tv.chain_transverse_function(4, mu=[1.0])
    with pytest.raises(tv.ParameterError, match="k"):
        tv.TransverseLaw(tv.ChainSystem(3), tv.chain_transverse_function(3), k=-2)
    with pytest.raises(tv.ShapeError, match="one gain per block"):
        tv.SaturatedLaw(tv.ChainSystem(3), tv.chain_transverse_function(3), k=[1, 2, 3])


def test_every_error_is_a_transverse_error_and_a_value_error():
    for cls in (tv.DimensionError, tv.ParameterError, tv.ShapeError, tv.NonFiniteError,
                tv.NotHurwitzError, tv.NotTransverseError):
        assert issubclass(cls, tv.TransverseError)
        assert issubclass(cls, ValueError)
