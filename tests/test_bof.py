"""Bag of features: codebook shape, normalised word histograms, determinism, estimator contract."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.exceptions import NotFittedError

from ffc_cad.learning.bof import BagOfFeatures


def _features(seed: int = 0, n: int = 12, d: int = 8) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    centres = rng.normal(scale=5.0, size=(4, d))
    return [centres[rng.integers(0, 4, size=rng.integers(20, 40))] + rng.normal(scale=0.1, size=(1, d))
            + rng.normal(scale=0.05, size=(1, d)) for _ in range(n)]


def test_codebook_and_rows() -> None:
    X = _features()
    bof = BagOfFeatures(n_words=4, random_state=0, n_init=2)
    assert bof.fit(X) is bof
    assert bof.codebook_.shape == (4, 8) and bof.n_features_in_ == 8
    H = bof.transform(X)
    assert H.shape == (12, 4) and np.allclose(H.sum(axis=1), 1.0) and (H >= 0).all()
    w = bof.assign(X[0])
    assert w.shape == (len(X[0]),) and w.dtype == np.int64
    assert np.allclose(H[0], np.bincount(w, minlength=4) / len(w))


def test_words_follow_clusters() -> None:
    X = _features()
    bof = BagOfFeatures(n_words=4, random_state=0, n_init=2).fit(X)
    stacked = np.concatenate(X)
    words = bof.assign(stacked)
    assert len(np.unique(words)) == 4
    # each word's descriptors are tight: within-word spread far below the centre spacing
    spread = max(np.linalg.norm(stacked[words == k] - bof.codebook_[k], axis=1).max() for k in range(4))
    assert spread < 1.5


def test_deterministic() -> None:
    X = _features(3)
    a = BagOfFeatures(n_words=5, random_state=7, n_init=2).fit(X)
    b = BagOfFeatures(n_words=5, random_state=7, n_init=2).fit(X)
    assert np.array_equal(a.codebook_, b.codebook_)
    assert np.array_equal(a.transform(X), b.transform(X))


def test_contract_and_errors() -> None:
    bof = BagOfFeatures(n_words=3, random_state=0, n_init=2)
    assert bof.get_params() == {"n_words": 3, "random_state": 0, "n_init": 2}
    with pytest.raises(NotFittedError):
        bof.transform(_features())
    with pytest.raises(ValueError):
        bof.fit([])
    with pytest.raises(ValueError):
        bof.fit([np.zeros((5, 3)), np.zeros((5, 4))])
    with pytest.raises(ValueError):
        BagOfFeatures(n_words=50, random_state=0, n_init=2).fit([np.zeros((5, 3))])
