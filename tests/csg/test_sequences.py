"""Subtraction sequences (TECHNIQUES.md §13): every generated sequence embeds every permutation,
checked by brute force for n ≤ 7, and the lengths are the documented ones."""

from __future__ import annotations

import itertools

import pytest

from chiaroscuro.techniques.csg import sequences as sq


def _brute_embeds(seq, perm) -> bool:
    """Independent subsequence test (index search, not the library's greedy iterator)."""
    pos = 0
    for x in perm:
        try:
            pos = seq.index(x, pos) + 1
        except ValueError:
            return False
    return True


@pytest.mark.parametrize("n", range(1, 8))
@pytest.mark.parametrize("name", ["simple", "bouncing", "schoenfield", "subtraction_sequence"])
def test_every_permutation_is_a_subsequence(name, n):
    seq = getattr(sq, name)(n)
    perms = list(itertools.permutations(range(n)))
    missing = [p for p in perms if not _brute_embeds(seq, p)]
    assert not missing, f"{name}({n}) misses {missing[:3]}"
    assert set(seq) <= set(range(n))


def test_lengths():
    assert [len(sq.simple(n)) for n in range(1, 8)] == [n * n - n + 1 for n in range(1, 8)]
    assert [len(sq.bouncing(n)) for n in range(1, 8)] == [n * n - n + 1 for n in range(1, 8)]
    assert [len(sq.schoenfield(n)) for n in range(4, 8)] == [12, 19, 28, 39]  # n² − 2n + 4
    assert all(len(sq.subtraction_sequence(n)) <= n * n - 2 * n + 4 for n in range(3, 30))


@pytest.mark.parametrize("n", range(2, 8))
def test_bounded_depth_complexity_sequences(n):
    """With at most k solids along any ray, k sweeps suffice: every ordering of every k-subset embeds."""
    for k in range(1, n + 1):
        seq = sq.subtraction_sequence(n, k)
        assert len(seq) == min(k * (n - 1) + 1, len(sq.subtraction_sequence(n)))
        for subset in itertools.combinations(range(n), k):
            for perm in itertools.permutations(subset):
                assert _brute_embeds(seq, perm), (n, k, perm)
        if k < n:  # and it is genuinely shorter than a full permutation-embedding sequence
            assert len(seq) < len(sq.subtraction_sequence(n)) or k * (n - 1) + 1 >= n * n - 2 * n + 4


def test_a_short_sequence_misses_a_permutation():
    """The check can fail: two sweeps (0 … 4 … 0) cannot visit 2, then 0, then 1."""
    seq = sq.bouncing(5, 2)
    assert not _brute_embeds(seq, (2, 0, 1, 3, 4)) and not sq.embeds_all(seq, 5) and sq.embeds_all(seq, 5, 2)
