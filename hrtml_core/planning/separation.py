"""Which cells a chef standing on a cell cuts off from another chef: one search, every cell.

The robot steps aside to a refuge that leaves the human a way past (see
`framework/robot/yielding.py`). Ranking refuges asks, for each candidate cell c,
which cells the human could no longer reach with the robot standing on c.
A search per candidate made that quadratic in the kitchen's size; a
depth-first search from the human's cell answers it for every c at once:
the cells cut off by c are those in the subtrees of c's children whose
subtree has no edge back above c (Tarjan's articulation points), and a
subtree is a contiguous range of the search's preorder. So counting the
cut-off cells of a set costs a few prefix-sum lookups per candidate.
"""

from __future__ import annotations

from collections.abc import Sequence


class Separation:
    """For a root cell of a grid graph (`nbr[c]`: neighbour indices, -1 for none)."""

    __slots__ = ("_cut", "order", "pre", "unreachable")

    def __init__(self, nbr: Sequence[Sequence[int]], root: int) -> None:
        n = len(nbr)
        pre = [-1] * n
        low = [0] * n
        parent = [-1] * n
        step = [0] * n
        cut: dict[int, list[tuple[int, int]]] = {}
        order = [root]
        pre[root] = 0
        stack = [root]
        while stack:
            v = stack[-1]
            links = nbr[v]
            if step[v] < len(links):
                w = links[step[v]]
                step[v] += 1
                if w < 0:
                    continue
                if pre[w] < 0:
                    parent[w] = v
                    pre[w] = low[w] = len(order)
                    order.append(w)
                    stack.append(w)
                elif w != parent[v] and pre[w] < low[v]:
                    low[v] = pre[w]
                continue
            stack.pop()
            p = parent[v]
            if p >= 0:
                low[p] = min(low[p], low[v])
                if low[v] >= pre[p]:  # v's subtree reaches the root only through p
                    cut.setdefault(p, []).append((pre[v], len(order)))
        self.pre = pre
        self.order = order
        self._cut = cut
        self.unreachable = sum(1 << c for c in range(n) if pre[c] < 0)
        """Bitmask of the cells the root cannot reach at all."""

    def lost_mask(self, c: int) -> int:
        """Bitmask of the cells the root cannot reach while cell c is blocked (c included)."""
        mask = self.unreachable | (1 << c)
        order = self.order
        for start, end in self._cut.get(c, ()):
            for v in order[start:end]:
                mask |= 1 << v
        return mask

    def counter(self, mask: int) -> LostCounter:
        """Counts of the cells of `mask` that each blocked cell cuts off (see `LostCounter`)."""
        return LostCounter(self, mask)


class LostCounter:
    """`count(c)` = how many cells of a fixed mask the root loses when c is blocked."""

    __slots__ = ("_mask", "_prefix", "_sep", "_unreached")

    def __init__(self, sep: Separation, mask: int) -> None:
        prefix = [0]
        total = 0
        for v in sep.order:
            total += mask >> v & 1
            prefix.append(total)
        self._sep = sep
        self._mask = mask
        self._prefix = prefix
        self._unreached = (sep.unreachable & mask).bit_count()

    def count(self, c: int) -> int:
        sep, prefix = self._sep, self._prefix
        if sep.pre[c] < 0:
            return self._unreached
        lost = self._unreached + (self._mask >> c & 1)
        for start, end in sep._cut.get(c, ()):
            lost += prefix[end] - prefix[start]
        return lost
