"""The states' mirror symmetry proposed from the Jacobian pattern (hlc/codegen/symmetry.py)."""

from __future__ import annotations

from hlc.codegen.symmetry import state_mirror
from hlc.ir.plan import SparsityPattern


def pattern(n: int, edges: list[tuple[int, int]]) -> SparsityPattern:
    """CSC pattern with the diagonal and every (row, column) of `edges` (x_col -> xdot_row)."""
    cols: list[set[int]] = [{j} for j in range(n)]
    for i, j in edges:
        cols[j].add(i)
    colptr, rowind = [0], []
    for rows in cols:
        rowind += sorted(rows)
        colptr.append(len(rowind))
    return SparsityPattern(tuple(colptr), tuple(rowind))


def both_ways(pairs: list[tuple[int, int]]) -> list[tuple[int, int]]:
    return pairs + [(j, i) for i, j in pairs]


def test_two_equal_branches_on_a_hub_are_mirrored():
    # hub 0; branch a: 1 - 2 - 3; branch b: 4 - 5 - 6
    edges = both_ways([(0, 1), (1, 2), (2, 3), (0, 4), (4, 5), (5, 6)])
    assert state_mirror(pattern(7, edges), [0] * 7) == (0, 4, 5, 6, 1, 2, 3)


def test_unequal_branches_have_no_mirror():
    # hub 0 with branches of one, two and three states
    edges = both_ways([(0, 1), (0, 2), (2, 3), (0, 4), (4, 5), (5, 6)])
    assert state_mirror(pattern(7, edges), [0] * 7) is None


def test_labels_tell_twins_apart():
    edges = both_ways([(0, 1), (1, 2), (0, 3), (3, 4)])
    assert state_mirror(pattern(5, edges), ["hub", "w", "phi", "w", "phi"]) == (0, 3, 4, 1, 2)
    assert state_mirror(pattern(5, edges), ["hub", "w", "phi", "w", "tau"]) is None


def test_directions_count():
    # the same undirected graph, but only branch a feeds back into the hub
    edges = both_ways([(1, 2), (4, 5)]) + [(1, 0), (4, 0), (0, 1)]
    assert state_mirror(pattern(6, edges), [0] * 6) is None


def test_the_largest_independent_swap_is_the_mirror():
    # hub 0 with two motors 1, 2 (each alone) and two branches 3 - 4 and 5 - 6: swapping the
    # motors and swapping the branches are separate symmetries; the branches' is the larger
    edges = both_ways([(0, 1), (0, 2), (0, 3), (3, 4), (0, 5), (5, 6)])
    assert state_mirror(pattern(7, edges), [0] * 7) == (0, 1, 2, 5, 6, 3, 4)


def test_a_symmetric_line_is_reversed():
    edges = both_ways([(0, 1), (1, 2), (2, 3), (3, 4)])
    assert state_mirror(pattern(5, edges), [0] * 5) == (4, 3, 2, 1, 0)


def test_a_line_with_different_ends_has_no_mirror():
    edges = both_ways([(0, 1), (1, 2), (2, 3)]) + [(0, 0)]
    labels = ["wall", "free", "free", "free"]
    assert state_mirror(pattern(4, edges), labels) is None
