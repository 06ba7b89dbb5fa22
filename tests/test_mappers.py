"""Step-length mappers: the paper's FIS (Section 5.4) and the lookup-table baseline."""

import json

import numpy as np
import pytest

from gaitlab.mappers import (
    PAPER_TABLE4,
    PAPER_TABLE5,
    FuzzyMapper,
    LookupTableMapper,
    MapperFileError,
    NotFittedError,
    StepLengthMapper,
    load_mapper,
)
from gaitlab.registry import mappers

X, Y = PAPER_TABLE4.step_lengths, PAPER_TABLE4.R


def fitted(kind: str, **params) -> StepLengthMapper:
    return mappers.get(kind)(**params).fit(X, Y)


def test_paper_table4_is_frozen():
    assert X.shape == (6,) and Y.shape == (6, 4)
    assert PAPER_TABLE4.columns == ("hs_support", "ks_support", "hs_swing", "ks_swing")
    with pytest.raises(ValueError):
        Y[0, 0] = 2.0


def test_registry_has_both_mappers():
    assert "fis" in mappers and "lookup" in mappers
    assert mappers.get("fis") is FuzzyMapper
    assert mappers.get("lookup") is LookupTableMapper


# -- FIS ---------------------------------------------------------------------------------


def test_fis_design_matrix_shape_and_rows():
    fis = FuzzyMapper()
    D = fis.normalise(X)
    np.testing.assert_allclose(D, [1.0, 0.8, 0.6, 0.4, 0.2, 0.0])
    U = fis.design_matrix(D)
    assert U.shape == (6, 10)
    wbar = U[:, 0::2]
    np.testing.assert_allclose(wbar.sum(axis=1), 1.0)  # eq. 38
    np.testing.assert_allclose(U[:, 1::2], wbar * D[:, None])  # eq. 43
    # eq. 36 by hand for one entry: rule 1 (c = 0.2) at D = 0.6
    mu = np.exp(-0.5 * ((0.6 - np.array(fis.centres)) / 0.3) ** 2)
    assert U[2, 0] == pytest.approx(mu[0] / mu.sum())


def test_fis_reproduces_table4():
    fis = fitted("fis")
    assert fis.consequents_.shape == (4, 5, 2)
    np.testing.assert_allclose(fis.predict(X), Y, atol=1e-6, rtol=0)
    assert (fis.step_length_min_, fis.step_length_max_) == (0.0, 0.05)


def test_fis_consequents_are_the_minimum_norm_least_squares_solution():
    fis = fitted("fis")
    U = fis.design_matrix(fis.normalise(X))
    K = fis.consequents_.reshape(4, 10).T
    np.testing.assert_allclose(K, np.linalg.pinv(U) @ Y, atol=1e-8)
    # orthogonal to the null space of U: no smaller-norm exact solution exists
    _, _, vt = np.linalg.svd(U)
    np.testing.assert_allclose(vt[6:] @ K, 0.0, atol=1e-9)


def test_fis_with_paper_table5_consequents():
    """Table 5 evaluated with this FIS (eqs. 36-40) reproduces Table 4 up to its misprint."""
    fis = FuzzyMapper()
    fis.fit(X, Y)
    fis.consequents_ = PAPER_TABLE5.copy()
    pred = fis.predict(X)
    # ks_support, hs_swing, ks_swing: within 1e-3 of Table 4 (4-decimal, ill-conditioned U)
    np.testing.assert_allclose(pred[:, 1:], Y[:, 1:], atol=1e-3, rtol=0)
    # hs_support as printed is far off; re-solving only (k_41, k_42) lands within 5e-3.
    assert np.abs(pred[:, 0] - Y[:, 0]).max() > 1.0
    U = fis.design_matrix(fis.normalise(X))
    k = PAPER_TABLE5[0].reshape(10).copy()
    k[6:8] = 0.0
    k[6:8] = np.linalg.lstsq(U[:, 6:8], Y[:, 0] - U @ k, rcond=None)[0]
    np.testing.assert_allclose(U @ k, Y[:, 0], atol=5e-3, rtol=0)


def test_fis_interpolates_between_rows():
    fis = fitted("fis")
    pred = fis.predict([0.041, 0.033, 0.025, 0.017])  # Section 6.7's commands
    assert pred.shape == (4, 4)
    assert np.all(np.isfinite(pred))
    assert fis.predict(0.03).shape == (1, 4)


# -- lookup table ------------------------------------------------------------------------


def test_lookup_linear_known_points_and_midpoints():
    lut = fitted("lookup")
    np.testing.assert_array_equal(lut.predict(X), Y)
    np.testing.assert_array_equal(lut.table_step_lengths_, np.sort(X))
    mids = [0.005, 0.015, 0.025, 0.035, 0.045]
    expected = [(Y[5] + Y[4]) / 2, (Y[4] + Y[3]) / 2, (Y[3] + Y[2]) / 2, (Y[2] + Y[1]) / 2,
                (Y[1] + Y[0]) / 2]  # fmt: skip
    np.testing.assert_allclose(lut.predict(mids), expected, atol=1e-12)
    np.testing.assert_allclose(lut.predict(0.0125), [0.75 * Y[4] + 0.25 * Y[3]], atol=1e-12)


def test_lookup_nearest_known_points_and_midpoints():
    lut = fitted("lookup", interpolation="nearest")
    np.testing.assert_array_equal(lut.predict(X), Y)
    np.testing.assert_array_equal(lut.predict([0.014, 0.016, 0.0449, 0.0451]), Y[[4, 3, 1, 0]])
    # an exact half-way query takes the shorter step's row (exact binary fractions here)
    exact = LookupTableMapper("nearest").fit([0.0, 0.25, 0.5], Y[[5, 3, 0]])
    np.testing.assert_array_equal(exact.predict([0.125, 0.375]), Y[[5, 3]])


def test_lookup_sorts_and_rejects_duplicates():
    lut = LookupTableMapper().fit(X[::-1], Y[::-1])
    np.testing.assert_array_equal(lut.predict(X), Y)
    with pytest.raises(ValueError, match="duplicate step length 0.02 m"):
        LookupTableMapper().fit([0.0, 0.02, 0.02], Y[:3])


# -- shared behaviour ----------------------------------------------------------------------


@pytest.mark.parametrize("kind", ["fis", "lookup"])
@pytest.mark.parametrize("bad", [0.06, -0.001, 1.0])
def test_predict_outside_range_raises(kind, bad):
    mapper = fitted(kind)
    msg = f"commanded step length {bad:g} m is outside the mapper's range [0, 0.05] m"
    with pytest.raises(ValueError) as info:
        mapper.predict([0.02, bad])
    assert str(info.value) == msg


@pytest.mark.parametrize("kind", ["fis", "lookup"])
def test_range_edges_and_round_off_are_inside(kind):
    mapper = fitted(kind)
    np.testing.assert_allclose(mapper.predict([0.1 * 0.5, 0.0]), Y[[0, 5]], atol=1e-6)


@pytest.mark.parametrize("kind", ["fis", "lookup"])
def test_predict_before_fit_raises(kind, tmp_path):
    mapper = mappers.get(kind)()
    with pytest.raises(NotFittedError, match="not fitted yet; call fit"):
        mapper.predict([0.01])
    with pytest.raises(NotFittedError):
        mapper.save(tmp_path / "m.json")


@pytest.mark.parametrize("kind", ["fis", "lookup"])
def test_fit_validates_input(kind):
    mapper = mappers.get(kind)()
    with pytest.raises(ValueError, match="R must have shape"):
        mapper.fit(X, Y[:, :3])
    with pytest.raises(ValueError, match="1-D"):
        mapper.fit(X[:, None], Y)
    with pytest.raises(ValueError, match="finite"):
        mapper.fit(np.where(X == 0.0, np.nan, X), Y)
    with pytest.raises(ValueError, match="two different step lengths"):
        mapper.fit([0.02], Y[:1])
    assert mapper.fit(X, Y) is mapper


@pytest.mark.parametrize(
    ("cls", "params", "needle"),
    [
        (FuzzyMapper, {"step_scale": 0.0}, "step_scale"),
        (FuzzyMapper, {"step_scale": -0.05}, "step_scale"),
        (FuzzyMapper, {"sigma": 0.0}, "sigma"),
        (FuzzyMapper, {"sigma": float("nan")}, "sigma"),
        (FuzzyMapper, {"centres": []}, "centres"),
        (FuzzyMapper, {"centres": [0.2, float("inf")]}, "centres"),
        (LookupTableMapper, {"interpolation": "cubic"}, "interpolation"),
    ],
)
def test_bad_hyperparameters_raise(cls, params, needle):
    with pytest.raises(ValueError, match=needle) as info:
        cls(**params)
    assert "\n" not in str(info.value)


def test_get_params_from_signature():
    fis = FuzzyMapper(sigma=0.25)
    assert fis.get_params() == {
        "step_scale": 0.05,
        "centres": [0.2, 0.4, 0.6, 0.8, 1.0],
        "sigma": 0.25,
    }
    fis.get_params()["centres"].append(9.0)
    assert len(fis.centres) == 5
    assert FuzzyMapper().centres is not FuzzyMapper().centres  # default list is copied
    assert LookupTableMapper("nearest").get_params() == {"interpolation": "nearest"}
    assert repr(LookupTableMapper()) == "LookupTableMapper(interpolation='linear')"


# -- save / load -------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kind", "params"),
    [("fis", {}), ("fis", {"sigma": 0.2, "centres": [0.0, 0.5, 1.0]}), ("lookup", {}),
     ("lookup", {"interpolation": "nearest"})],
)  # fmt: skip
def test_save_load_round_trip(kind, params, tmp_path):
    mapper = fitted(kind, **params)
    path = mapper.save(tmp_path / "mapper.json")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["mapper.json"]  # no temp file left
    state = json.loads(path.read_text())
    assert state["mapper"] == kind and state["format_version"] == 1
    loaded = load_mapper(path)
    assert type(loaded) is type(mapper)
    assert loaded.get_params() == mapper.get_params()
    query = np.linspace(0.0, 0.05, 101)
    np.testing.assert_array_equal(loaded.predict(query), mapper.predict(query))
    mapper.save(path)  # overwriting an existing file works too
    np.testing.assert_array_equal(load_mapper(str(path)).predict(query), mapper.predict(query))


def _write(tmp_path, state) -> str:
    path = tmp_path / "m.json"
    path.write_text(state if isinstance(state, str) else json.dumps(state))
    return str(path)


def _state(kind="fis") -> dict:
    return fitted(kind).to_state()


def _assert_file_error(path, needle):
    with pytest.raises(MapperFileError) as info:
        load_mapper(path)
    msg = str(info.value)
    assert path in msg and needle in msg and "\n" not in msg
    assert isinstance(info.value, ValueError)


def test_load_missing_file(tmp_path):
    _assert_file_error(str(tmp_path / "nope.json"), "no such file")


def test_load_directory(tmp_path):
    _assert_file_error(str(tmp_path), "cannot read")


def test_load_corrupt_json(tmp_path):
    text = json.dumps(_state())
    _assert_file_error(_write(tmp_path, text[: len(text) // 2]), "invalid JSON")
    _assert_file_error(_write(tmp_path, ""), "invalid JSON")
    _assert_file_error(_write(tmp_path, "[1, 2]"), "expected a JSON object")


def test_load_unknown_mapper(tmp_path):
    state = _state()
    state["mapper"] = "anfis2"
    _assert_file_error(_write(tmp_path, state), "unknown mapper 'anfis2'; available: fis")


@pytest.mark.parametrize("key", ["format_version", "mapper", "params", "fitted"])
def test_load_missing_top_level_field(tmp_path, key):
    state = _state()
    del state[key]
    _assert_file_error(_write(tmp_path, state), f"field {key!r} is missing")


def test_load_bad_format_version(tmp_path):
    state = _state()
    state["format_version"] = 99
    _assert_file_error(_write(tmp_path, state), "unsupported format_version 99")


@pytest.mark.parametrize(
    "outputs", [["hs_support"] * 4, ["ks_support", "hs_support", "hs_swing", "ks_swing"], "x"]
)
def test_load_outputs_in_another_order_than_table4s(tmp_path, outputs):
    """A file's R factors are applied in Table 4's order; one declaring another is refused
    (it was read and then ignored)."""
    state = _state()
    state["outputs"] = outputs
    _assert_file_error(_write(tmp_path, state), f"outputs {outputs!r}; allowed: [")
    del state["outputs"]  # a file that declares none is read in Table 4's order
    assert load_mapper(_write(tmp_path, state)).name == "fis"


@pytest.mark.parametrize("kind", ["fis", "lookup"])
def test_load_missing_fitted_field(tmp_path, kind):
    state = _state(kind)
    attr = {"fis": "consequents_", "lookup": "table_R_"}[kind]
    del state["fitted"][attr]
    _assert_file_error(_write(tmp_path, state), f"fitted field '{attr}' is missing")
    state = _state(kind)
    del state["fitted"]["step_length_max_"]
    _assert_file_error(_write(tmp_path, state), "fitted field 'step_length_max_' is missing")


def test_load_ill_shaped_fields(tmp_path):
    state = _state("fis")
    state["fitted"]["consequents_"] = state["fitted"]["consequents_"][:3]
    _assert_file_error(_write(tmp_path, state), "has shape (3, 5, 2), expected (4, 5, 2)")
    state = _state("fis")
    state["params"]["centres"] = [0.5, 1.0]  # consequents_ still has 5 rules
    _assert_file_error(_write(tmp_path, state), "expected (4, 2, 2)")
    state = _state("fis")
    state["fitted"]["consequents_"] = "oops"
    _assert_file_error(_write(tmp_path, state), "not a numeric array")
    state = _state("lookup")
    state["fitted"]["table_R_"] = state["fitted"]["table_R_"][:4]
    _assert_file_error(_write(tmp_path, state), "table_R_ has 4 rows")
    state = _state("lookup")
    state["fitted"]["table_step_lengths_"] = state["fitted"]["table_step_lengths_"][::-1]
    _assert_file_error(_write(tmp_path, state), "strictly increasing")


def test_load_bad_params(tmp_path):
    state = _state("fis")
    state["params"]["sigma"] = -1.0
    _assert_file_error(_write(tmp_path, state), "invalid hyperparameters: sigma")
    state = _state("fis")
    del state["params"]["sigma"]
    _assert_file_error(_write(tmp_path, state), "missing from 'params': sigma")
    state = _state("lookup")
    state["params"]["order"] = 3
    _assert_file_error(_write(tmp_path, state), "unexpected hyperparameter(s) in 'params': order")
    state = _state("lookup")
    state["params"] = [1]
    _assert_file_error(_write(tmp_path, state), "'params' must be an object")
