"""Assertions the test modules share (``tests`` is on pytest's ``pythonpath``)."""

import numpy as np


def assert_same(a, b):
    """``a`` and ``b`` are equal, recursively through dicts, tuples, lists and arrays (arrays exactly)."""
    if isinstance(a, dict):
        assert a.keys() == b.keys()
        for k in a:
            assert_same(a[k], b[k])
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b)
        for x, y in zip(a, b, strict=True):
            assert_same(x, y)
    elif isinstance(a, np.ndarray):
        np.testing.assert_array_equal(a, b)
    else:
        assert a == b
