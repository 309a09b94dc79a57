"""Eq. (45) of Jiang et al. (WELiBot): the moving RMS V(t) of an EMG record, offline over a whole record and online
per sample with its mean over a motion (the MAV the paper compares).

The online update is one compiled call (numba, cached on disk; imported with `srl_gym.envs.welibot`, i.e. by
``gym.make``, never by ``import srl_gym``): each sample adds a row of squares and of their cumulative sums, the
trailing RMS sums the last window's squares, and only the last ``half`` centred windows of the MAV still change
(they are truncated at the record's end), so a sample costs O(window), not O(record).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

EMG_WINDOW_S = 0.3  # eq. (45): T = 300 ms


def emg_rms(a, dt: float, window: float = EMG_WINDOW_S) -> np.ndarray:
    """Moving RMS V(t) = sqrt(1/T int_{-T/2}^{T/2} e^2(t + tau) dtau) of a sampled signal along axis 0, eq. (45)
    (the window is truncated at the ends of the record)."""
    a = np.asarray(a, dtype=float)
    half = max(int(round(0.5 * window / dt)), 0)
    c = np.concatenate([np.zeros((1,) + a.shape[1:]), np.cumsum(a**2, axis=0)])
    n = len(a)
    i = np.arange(n)
    lo, hi = np.maximum(i - half, 0), np.minimum(i + half + 1, n)
    shape = (-1,) + (1,) * (a.ndim - 1)
    return np.sqrt((c[hi] - c[lo]) / (hi - lo).reshape(shape))


@njit(cache=True)
def _append(c, sq, counts, a, in_motion, half, size, done, mav):
    """Add sample ``a`` as row counts[0] + 1 of the squares ``sq`` and their cumulative sums ``c`` (row 0 = 0).
    Returns (2, width): the RMS of the last ``size`` samples (their squares summed directly, no cancellation), and
    the mean of eq. 45's centred RMS (half-width ``half``) over the motion's samples (``counts[1]`` of them, the
    record's first; ``counts[2]`` of their windows are complete, their RMS summed in ``done``; ``mav`` keeps the
    last mean)."""
    n = counts[0] + 1
    w = a.shape[0]
    for j in range(w):
        sq[n, j] = a[j] * a[j]
        c[n, j] = c[n - 1, j] + sq[n, j]
    counts[0] = n
    out = np.empty((2, w))
    lo = max(n - size, 0)
    for j in range(w):
        s = 0.0
        for k in range(lo + 1, n + 1):
            s += sq[k, j]
        out[0, j] = math.sqrt(s / (n - lo))
    if in_motion:
        m = counts[1] + 1
        counts[1] = m
        i = counts[2]
        while i + half + 1 <= m:  # window [i - half, i + half] is complete from now on
            lo = max(i - half, 0)
            hi = i + half + 1
            for j in range(w):
                done[j] += math.sqrt((c[hi, j] - c[lo, j]) / (hi - lo))
            i += 1
        counts[2] = i
        for j in range(w):
            s = done[j]
            for k in range(i, m):  # the open windows, truncated at the record's end
                lo = max(k - half, 0)
                s += math.sqrt(max(c[m, j] - c[lo, j], 0.0) / (m - lo))
            mav[j] = s / m
    for j in range(w):
        out[1, j] = mav[j]
    return out


class EMGWindows:
    """Online eq. (45) of a signal with ``width`` channels sampled every ``dt``: :meth:`append` gives the trailing RMS
    (the last ``round(window / dt)`` samples) and the MAV, the mean of the centred moving RMS over the motion's
    samples so far (``emg_rms(a[:n], dt, window).mean(axis=0)``; frozen once the motion is over)."""

    def __init__(self, width: int, dt: float, window: float = EMG_WINDOW_S):
        self.half = max(int(round(0.5 * window / dt)), 0)
        self.size = max(int(round(window / dt)), 1)
        self._c = np.zeros((256, int(width)))  # cumulative sums of a^2, row 0 = 0 (grown as needed)
        self._sq = np.zeros((256, int(width)))  # a^2, row k = sample k
        self._counts = np.zeros(3, dtype=np.int64)  # samples, motion samples, complete MAV windows
        self._done = np.zeros(int(width))
        self._mav = np.zeros(int(width))

    def __len__(self) -> int:
        return int(self._counts[0])

    @property
    def motion_samples(self) -> int:
        return int(self._counts[1])

    def append(self, a: np.ndarray, in_motion: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Add one sample (width,) [activation]; returns (trailing RMS, MAV over the motion) (width,) each. The
        motion's samples come first: ValueError for a motion sample after the motion ended."""
        counts = self._counts
        if in_motion and counts[1] != counts[0]:
            raise ValueError(f"EMGWindows: a motion sample after {counts[1]} motion and {counts[0] - counts[1]} "
                             f"later samples; the motion's samples come first")
        if counts[0] + 1 >= len(self._c):
            self._c, self._sq = (np.concatenate([x, np.zeros_like(x)]) for x in (self._c, self._sq))
        a = np.asarray(a, dtype=np.float64)
        if a.shape != self._done.shape:
            raise ValueError(f"EMGWindows: a sample has {self._done.shape[0]} channels, got shape {a.shape}")
        out = _append(self._c, self._sq, counts, a, bool(in_motion), self.half, self.size, self._done, self._mav)
        return out[0], out[1]
