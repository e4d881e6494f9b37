"""The one frame stack (SPEC §5): oldest first, zero-padded, some rows at a time, rows added on the way."""

import numpy as np

from marine_pz.perception.frame_stack import FrameStack


def test_pushing_some_rows_leaves_the_others_as_they_were():
    stack = FrameStack(3, 2, 2)
    stack.push(np.array([[1.0, 1.0], [2.0, 2.0], [3.0, 3.0]]))
    out = stack.push(np.array([[9.0, 9.0]]), rows=np.array([1]))
    np.testing.assert_array_equal(out, [[2.0, 2.0, 9.0, 9.0]])
    np.testing.assert_array_equal(stack.buffer, [[0, 0, 1, 1], [2, 2, 9, 9], [0, 0, 3, 3]])
    stack.add_rows(2)
    assert stack.buffer.shape == (5, 4) and not stack.buffer[3:].any()
    np.testing.assert_array_equal(stack.push(np.array([[5.0, 6.0]]), rows=np.array([4])), [[0, 0, 5, 6]])
    stack.reset(np.array([True, False, False, False, True]))
    np.testing.assert_array_equal(stack.buffer[[0, 4]], 0.0)
    np.testing.assert_array_equal(stack.buffer[1], [2, 2, 9, 9])
