"""How much of a demonstration a live model covers (the model JSON's optional ``coverage``).

A node that models what came (a node upstream died, messages were lost) must not publish
it as the whole demonstration. The evidence of what was there, without ROS:

- the contact sets' observation indices (0-based per demonstration): a gap or a late first
  index shows observations that never came;
- the poses announced upstream (the tracker's stamps from the first observation on);
- the demonstration's end stamp (``demo/end``) after the last observation that came, in
  median frame intervals.

``coverage(...)`` returns ``{"observations": n, "expected": m}``; the model is partial when
n < m, and the executor then refuses it unless asked.
"""

import numpy as np

STAMP_EPS_S = 1e-6  # stamps this close are the same observation


def coverage(t, indices, announced=(), end_t=None):
    """{"observations": n, "expected": m} of observations at times t (n,) with indices (n,).

    announced : stamps [s] of the poses published upstream for this demonstration;
    end_t : stamp [s] of the demonstration's last observation, when announced.
    """
    t = np.asarray(t, dtype=float)
    n = len(t)
    expected = n
    if len(indices):
        expected = max(expected, int(max(indices)) + 1)
    if n and len(announced):
        a = np.asarray(sorted(announced), dtype=float)
        expected = max(expected, int(np.count_nonzero(a >= t[0] - STAMP_EPS_S)))
    if n >= 2 and end_t is not None and end_t > t[-1] + STAMP_EPS_S:
        frame = float(np.median(np.diff(t)))
        missing = int(np.ceil((end_t - t[-1]) / frame - 1e-6)) if frame > 0 else 1
        expected = max(expected, n + max(missing, 1))
    return {"observations": n, "expected": expected}
