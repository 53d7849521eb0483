"""Subtraction sequences for SCS (TECHNIQUES.md §13).

SCS subtracts convex solids one at a time; a pixel is right once the
sequence has visited the solids it needs in the order they lie along its
ray.  That order is unknown, so the sequence must contain *every*
permutation of the n solids as a subsequence ("permutation-embedding").

- `simple(n)`: 0, 1, …, n−1 repeated: n² − n + 1 steps.
- `bouncing(n, sweeps)`: 0 … n−1 … 0 … (sweeps) · (n − 1) + 1 steps; with
  `sweeps` = n it embeds every permutation; with `sweeps` = k it embeds every
  ordering of any k of the solids — enough when no ray meets more than k of
  them (the depth complexity), as OpenCSG's depth-complexity sampling uses.
- `schoenfield(n)`: n² − 2n + 4 steps for n ≥ 3 (OpenCSG's sequencer, OEIS
  A062714 upper bound), the shortest known general construction.

`subtraction_sequence(n, depth_complexity)` returns the shortest of these
that is valid for the given bound.
"""

from __future__ import annotations

import itertools

__all__ = ["simple", "bouncing", "schoenfield", "subtraction_sequence", "embeds", "embeds_all"]


def simple(n: int) -> list:
    """i mod n for n² − n + 1 steps."""
    if n <= 0:
        return []
    return [p % n for p in range(n * (n - 1) + 1)]


def bouncing(n: int, sweeps: int | None = None) -> list:
    """0 … n−1 … 0 …: `sweeps` passes over the solids (default n), sweeps·(n−1) + 1 steps."""
    if n <= 0:
        return []
    if n == 1:
        return [0]
    k = n if sweeps is None else max(1, min(int(sweeps), n))
    out = []
    for p in range(k * (n - 1) + 1):
        w = p % (2 * n - 2)
        out.append(w if w < n else 2 * n - 2 - w)
    return out


def schoenfield(n: int) -> list:
    """OpenCSG's n² − 2n + 4 sequence (n ≥ 3; [0] and [0, 1, 0] below)."""
    if n <= 0:
        return []
    if n == 1:
        return [0]
    if n == 2:
        return [0, 1, 0]
    out = []
    for p in range(n * n - 2 * n + 4):
        if p < n:
            out.append(p)
        elif (p - 1) % (n - 1) == 0:
            out.append(0)
        else:
            out.append((p * (n - 2) // (n - 1)) % (n - 1) + 1)
    return out


def subtraction_sequence(n: int, depth_complexity: int | None = None) -> list:
    """The shortest sequence embedding every ordering of any `depth_complexity` of n solids (all n if None)."""
    if n <= 0:
        return []
    k = n if depth_complexity is None else max(1, min(int(depth_complexity), n))
    candidates = [bouncing(n, k)]
    if k == n:
        candidates += [schoenfield(n), simple(n)]
    return min(candidates, key=len)


def embeds(sequence, order) -> bool:
    """Whether `order` is a subsequence of `sequence` (greedy)."""
    it = iter(sequence)
    return all(any(x == y for x in it) for y in order)


def embeds_all(sequence, n: int, k: int | None = None) -> bool:
    """Brute force: every ordering of every k-subset of range(n) (all n if None) is a subsequence."""
    k = n if k is None else k
    return all(embeds(sequence, perm) for perm in itertools.permutations(range(n), k))
