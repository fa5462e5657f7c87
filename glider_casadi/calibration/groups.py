"""Segmentation of a flight record into dives, profiles and segments, for parameters fitted per
group (``calibrate(..., per={"vbd_bias": "dive"})``) and for the RMS per dive.

* ``"dive"``: a ``dive`` series of the data when it has one (the readers of Seaglider per-dive
  files and OG1 records write it); otherwise from the pressure record: a dive is a descent and
  the ascent after it, starting at each pressure minimum (turning point).
* ``"profile"``: each descent and each ascent separately, between turning points of pressure.
* ``"segment"``: the record cut at time gaps only (and at dive-number changes when there is a
  ``dive`` series).

Turning points are those of the pressure record with a hysteresis of ``TURN_HYSTERESIS`` of its
range (at least ``MIN_TURN_PA``), so sensor noise and small wiggles do not start a profile;
every kind also cuts at a time gap (a step over ``GAP_FACTOR`` times the median step).
"""

from __future__ import annotations

import numpy as np

from glider_casadi.errors import CalibrationError

KINDS = ("dive", "profile", "segment")
TURN_HYSTERESIS = 0.1  # of the pressure range
MIN_TURN_PA = 2e4  # [Pa] 2 dbar
GAP_FACTOR = 10.0


def time_gaps(time: np.ndarray) -> np.ndarray:
    """Boolean over samples: True where a new segment starts after a time gap (step over
    GAP_FACTOR x the median step; the first sample is True)."""
    time = np.asarray(time, float)
    start = np.zeros(time.size, bool)
    if time.size:
        start[0] = True
    if time.size > 2:
        step = np.diff(time)
        finite = step[np.isfinite(step) & (step > 0)]
        if finite.size:
            start[1:] |= step > GAP_FACTOR * float(np.median(finite))
    return start


def turning_points(pressure: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Indices of the pressure minima and maxima (zig-zag with hysteresis; NaN skipped)."""
    p = np.asarray(pressure, float)
    finite = np.nonzero(np.isfinite(p))[0]
    if finite.size < 2:
        return np.array([], int), np.array([], int)
    span = float(np.nanmax(p) - np.nanmin(p))
    h = max(TURN_HYSTERESIS * span, MIN_TURN_PA) if span > 0 else np.inf
    minima, maxima = [], []
    lo = hi = finite[0]
    direction = 0  # +1 descending (pressure rising), -1 ascending, 0 not yet known
    for i in finite[1:]:
        if direction >= 0 and p[i] > p[hi]:
            hi = i
        if direction <= 0 and p[i] < p[lo]:
            lo = i
        if direction >= 0 and p[hi] - p[i] > h:  # the maximum at hi: now ascending
            if direction == 0:
                minima.append(lo)
            maxima.append(hi)
            direction, lo = -1, i
        elif direction <= 0 and p[i] - p[lo] > h:  # the minimum at lo: now descending
            minima.append(lo)
            direction, hi = 1, i
    return np.array(sorted(set(minima)), int), np.array(sorted(set(maxima)), int)


def segment_labels(kind: str, *, time=None, pressure=None, dive=None) -> np.ndarray:
    """Integer group label of every sample for ``kind`` ("dive", "profile", "segment"): dive
    numbers from a ``dive`` series where given (split further at time gaps), else counted from 0."""
    if kind not in KINDS:
        raise CalibrationError(f"a group must be one of {KINDS}, got {kind!r}")
    n = next(np.size(v) for v in (dive, pressure, time) if v is not None)
    start = time_gaps(time) if time is not None else np.eye(1, n, 0, dtype=bool)[0]
    if dive is not None:
        d = np.asarray(dive, float)
        start[1:] |= d[1:] != d[:-1]
    if kind == "profile" or (kind == "dive" and dive is None):
        if pressure is None:
            raise CalibrationError(
                f"grouping by {kind} needs a 'dive' series or the pressure record; the data have neither"
            )
        pressure = np.asarray(pressure, float)
        edges = [*np.nonzero(start)[0].tolist(), n]
        for a, b in zip(edges[:-1], edges[1:], strict=True):  # turns within each piece between gaps
            minima, maxima = turning_points(pressure[a:b])
            cuts = minima if kind == "dive" else np.union1d(minima, maxima)
            start[a + cuts[cuts > 0]] = True
    labels = np.cumsum(start) - 1
    if dive is not None and kind == "dive":
        d = np.asarray(dive, float)
        if np.all(np.isfinite(d)) and np.all(d == np.round(d)):
            return d.astype(int)  # labelled by dive number (a dive split by a gap keeps its number)
    return labels.astype(int)
