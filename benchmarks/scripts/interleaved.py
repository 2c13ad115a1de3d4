"""Interleaved wall-clock timing shared by the import throughput scripts.

Every repeat runs each function once, one after the other, so load that comes and goes on
a shared machine falls on all of them alike, and each repeat starts one function later
than the one before (repeat i runs them from number i mod n on), so every side runs in
every position equally often: what a run leaves behind (page cache, the file system's
journal) then weighs on no side more than another. The same statistics are applied to every
side: the median wall time over the repeats, its quartiles (the spread), and, for a pair
of sides, the ratio of the medians together with the quartiles of the per-repeat ratios
(each repeat's two times are measured seconds apart, so the spread of that ratio shows
how far noise moves the headline one).
"""

import statistics
import time


def interleaved_times(fns, repeats):
    """Wall times (s) of each of `fns` over `repeats` repeats, interleaved in rotating
    order; the times come back in the order of `fns`."""
    times = [[] for _ in fns]
    for r in range(repeats):
        for k in range(len(fns)):
            i = (r + k) % len(fns)
            t0 = time.perf_counter()
            fns[i]()
            times[i].append(time.perf_counter() - t0)
    return times


def quartiles(values):
    """(first quartile, median, third quartile) of `values`; the value itself when alone."""
    if len(values) < 2:
        return (values[0], values[0], values[0])
    q1, q2, q3 = statistics.quantiles(values, n=4, method="inclusive")
    return (q1, q2, q3)


def ratio_spread(slow, fast):
    """Quartiles of the per-repeat ratios slow[i] / fast[i]."""
    return quartiles([s / f for s, f in zip(slow, fast)])
