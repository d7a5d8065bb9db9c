"""core.rows.unique_rows (the native hash pass with tagged, prefetched slots) against a numpy
reference: clusters numbered by first occurrence, 0.0 == -0.0, a row with nan equal to nothing."""

from __future__ import annotations

import numpy as np
import pytest

from meshtool.core.rows import unique_rows


def reference(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(inverse, first) by sorting: equal rows (as numbers) share a cluster, nan rows are alone."""
    X = X + 0.0  # -0.0 -> 0.0
    n = len(X)
    nan = np.isnan(X).any(axis=1) if X.size else np.zeros(n, bool)
    key = X.copy()
    _, first_of, inverse = np.unique(key[~nan], axis=0, return_index=True, return_inverse=True)
    cluster_row = np.empty(n, np.int64)
    rows = np.flatnonzero(~nan)
    cluster_row[rows] = rows[first_of[inverse.ravel()]]
    cluster_row[nan] = np.flatnonzero(nan)
    first = np.flatnonzero(cluster_row == np.arange(n))
    number = np.full(n, -1, np.int64)
    number[first] = np.arange(len(first))
    return number[cluster_row], first


@pytest.mark.parametrize("n", [0, 1, 2, 7, 8, 9, 17, 1000, 70000])
@pytest.mark.parametrize("k", [1, 2, 3, 5])
def test_unique_rows_is_the_sorted_reference(n, k):
    rng = np.random.default_rng(n * 10 + k)
    X = rng.integers(-2, 3, (n, k)).astype(float)  # many repeats (tags equal, rows compared)
    if n > 4:
        X[rng.random(n) < 0.3] = rng.random((1, k))  # one repeated random row
        X[:: 5] *= -1.0  # -0.0 among the zeros
        X[3, 0] = np.nan
        X[4] = X[3]  # nan rows stay apart, even bit-equal ones
    inverse, first = unique_rows(X)
    ref_inverse, ref_first = reference(X)
    np.testing.assert_array_equal(inverse, ref_inverse)
    np.testing.assert_array_equal(first, ref_first)


def test_unique_rows_of_distinct_rows_keep_their_order():
    # a table larger than the cache, rows all distinct: every row opens its cluster
    X = np.random.default_rng(1).random((300000, 3))
    inverse, first = unique_rows(np.vstack([X, X[::-1]]))
    np.testing.assert_array_equal(first, np.arange(300000))
    np.testing.assert_array_equal(inverse[:300000], np.arange(300000))
    np.testing.assert_array_equal(inverse[300000:], np.arange(300000)[::-1])
