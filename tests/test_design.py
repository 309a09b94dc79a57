import math

import numpy as np
import pytest

from srl_gym.design import DESIGN_LB, DESIGN_UB, PRESETS, SRLDesign, validate_design_array
from srl_gym.errors import InvalidDesignError, SRLGymError


def test_presets_match_huo2025():
    opt = SRLDesign.preset("huo2025_optimal")
    assert opt.link_lengths == (0.10, 0.40, 0.29, 0.21)
    assert opt.c == 0.19
    base = SRLDesign.preset("huo2025_baseline")
    assert base.link_lengths == (0.25, 0.25, 0.25, 0.25) and base.c == 0.0
    assert set(PRESETS) == {"huo2025_optimal", "huo2025_baseline"}


def test_bounds_are_huo_eq3_and_read_only():
    np.testing.assert_array_equal(DESIGN_LB, [0.1, 0.1, 0.1, 0.1, -0.5])
    np.testing.assert_array_equal(DESIGN_UB, [0.6, 0.6, 0.6, 0.6, 0.5])
    with pytest.raises(ValueError):
        SRLDesign.LB[0] = 0.0


def test_vector_round_trip_and_frozen():
    x = np.array([0.2, 0.3, 0.4, 0.5, -0.1])
    d = SRLDesign.from_vector(x)
    np.testing.assert_array_equal(d.to_vector(), x)
    assert SRLDesign.from_vector(d.to_vector()) == d
    assert d.total_length == pytest.approx(1.4)
    v = d.to_vector()
    v[0] = 0.6  # a copy: the design is unchanged
    assert d.link_lengths[0] == 0.2
    with pytest.raises(AttributeError):
        d.c = 0.3  # type: ignore[misc]


def test_bounds_inclusive():
    SRLDesign.from_vector(DESIGN_LB)
    SRLDesign.from_vector(DESIGN_UB)


@pytest.mark.parametrize(
    "index,value,words",
    [
        (0, math.nan, ["l1", "NaN"]),
        (1, math.inf, ["l2", "inf"]),
        (2, -0.2, ["l3", "-0.2", "positive"]),
        (3, 0.61, ["l4", "0.61", "upper bound 0.6"]),
        (0, 0.05, ["l1", "0.05", "lower bound 0.1"]),
        (4, 0.7, ["c", "0.7", "upper bound 0.5"]),
        (4, -0.51, ["c", "-0.51", "lower bound -0.5"]),
        (4, -math.inf, ["c", "-inf"]),
    ],
)
def test_invalid_values_name_the_field(index, value, words):
    x = [0.2, 0.3, 0.3, 0.2, 0.0]
    x[index] = value
    with pytest.raises(InvalidDesignError) as exc:
        SRLDesign.from_vector(x)
    for w in words:
        assert w in str(exc.value)
    assert isinstance(exc.value, SRLGymError)


@pytest.mark.parametrize("x", [[0.2, 0.3, 0.3, 0.2], [0.2] * 6, []])
def test_wrong_length(x):
    with pytest.raises(InvalidDesignError, match="5 entries"):
        SRLDesign.from_vector(x)


def test_wrong_link_count_and_types():
    with pytest.raises(InvalidDesignError, match="link_lengths must have 4"):
        SRLDesign(link_lengths=(0.2, 0.3, 0.3), c=0.0)
    with pytest.raises(InvalidDesignError, match="l2"):
        SRLDesign(link_lengths=(0.2, "0.3", 0.3, 0.2), c=0.0)
    with pytest.raises(InvalidDesignError, match="c must be a number"):
        SRLDesign(link_lengths=(0.2, 0.3, 0.3, 0.2), c=True)


def test_coerce_and_unknown_preset():
    assert SRLDesign.coerce(None) == PRESETS["huo2025_optimal"]
    assert SRLDesign.coerce("huo2025_baseline") == PRESETS["huo2025_baseline"]
    assert SRLDesign.coerce([0.1, 0.4, 0.29, 0.21, 0.19]) == PRESETS["huo2025_optimal"]
    with pytest.raises(InvalidDesignError, match="did you mean 'huo2025_optimal'"):
        SRLDesign.coerce("huo2025_optimum")


def test_validate_population():
    X = np.array([[0.2, 0.3, 0.3, 0.2, 0.0], [0.2, 0.3, 0.7, 0.2, 0.0]])
    with pytest.raises(InvalidDesignError, match="l3 = 0.7"):
        validate_design_array(X)
    with pytest.raises(InvalidDesignError, match=r"shape \(n, 5\)"):
        validate_design_array(np.zeros((3, 4)))
    ok = validate_design_array(X[:1])
    assert ok.shape == (1, 5) and ok is not X
