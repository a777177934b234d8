"""Savitzky-Golay smoothing in numpy (the baseline filter of the benchmark).

Each output sample is the value at its position of the least-squares polynomial of degree
``order`` through the ``window`` samples around it (samples assumed evenly spaced); near the
ends the polynomial through the first / last ``window`` samples is evaluated instead.
"""

import numpy as np


def savgol_coefficients(window, order):
    """(window,) convolution weights of the centre value."""
    if window % 2 != 1 or window < 1 or not 0 <= order < window:
        raise ValueError("window must be odd and larger than order")
    m = window // 2
    x = np.arange(-m, m + 1, dtype=float)
    vander = np.vander(x, order + 1, increasing=True)  # (window, order+1)
    return np.linalg.pinv(vander)[0]


def savgol(values, window=9, order=2):
    """Smooth values (N,) or (N, K) along axis 0; window is shrunk (odd) when N is small."""
    y = np.asarray(values, dtype=float)
    flat = y.ndim == 1
    y = y.reshape(len(y), -1)
    n = len(y)
    window = min(window, n if n % 2 else n - 1)
    if window <= order:
        return y.ravel() if flat else y.copy()
    m = window // 2
    c = savgol_coefficients(window, order)
    out = np.empty_like(y)
    for k in range(y.shape[1]):
        out[m:n - m, k] = np.convolve(y[:, k], c[::-1], mode="valid")
    x = np.arange(window, dtype=float)
    for idx, sl in ((np.arange(m), slice(0, window)), (np.arange(n - m, n), slice(n - window, n))):
        coef = np.polynomial.polynomial.polyfit(x, y[sl], order)  # (order+1, K)
        pos = idx - sl.start
        out[idx] = np.polynomial.polynomial.polyval(pos, coef).T
    return out.ravel() if flat else out
