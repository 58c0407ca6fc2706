"""Drawing of a bond graph: elements as labels, bonds with their half-arrow (power
direction) and causal stroke (at the end that receives the effort).

Takes any object with ``elements`` (name -> element with ``kind``), ``bonds`` (with
``name``, ``tail``, ``head``) and ``positions`` (name -> (x, y), may be partial), and a
causality with ``effort_to`` (bond -> element); elements without a position are laid out
in layers by their distance from the first element.
"""

from __future__ import annotations

from collections import deque
from pathlib import Path

import numpy as np

from .save import save_figure

__all__ = ["layout", "plot_bond_graph"]


def layout(graph) -> dict[str, tuple[float, float]]:
    """Positions of the elements: the graph's own, else layers by breadth-first
    distance from the first element (x the layer, y spread within it)."""
    pos = dict(getattr(graph, "positions", {}) or {})
    names = list(graph.elements)
    missing = [n for n in names if n not in pos]
    if not missing:
        return pos
    nbrs = {n: [] for n in names}
    for b in graph.bonds:
        nbrs[b.tail].append(b.head)
        nbrs[b.head].append(b.tail)
    depth: dict[str, int] = {}
    for start in names:
        if start in depth:
            continue
        base = max(depth.values(), default=-1) + 1
        depth[start] = base
        queue = deque([start])
        while queue:
            n = queue.popleft()
            for m in nbrs[n]:
                if m not in depth:
                    depth[m] = depth[n] + 1
                    queue.append(m)
    layers: dict[int, list[str]] = {}
    for n in missing:
        layers.setdefault(depth[n], []).append(n)
    for d, members in layers.items():
        for k, n in enumerate(members):
            pos[n] = (float(d), float(k - (len(members) - 1) / 2))
    return pos


def _clearance(text: str, direction) -> float:
    """Distance from a label's centre to where a bond along ``direction`` may start
    (about half the label's width across, its half height up and down)."""
    return max(0.15, abs(direction[0]) * 0.045 * len(text) + abs(direction[1]) * 0.15)


def plot_bond_graph(graph, causality, path: str | Path | None = None, *, ax=None):
    """Draw ``graph`` with the strokes of ``causality``; returns the Figure (saved to
    ``path`` if given)."""
    import matplotlib.pyplot as plt

    pos = layout(graph)
    if ax is None:
        fig, ax = plt.subplots(figsize=(7, 4.5))
    else:
        fig = ax.figure
    labels = {name: el.kind if el.kind in ("0", "1") else f"{el.kind}:{name}"
              for name, el in graph.elements.items()}
    for name, text in labels.items():
        x, y = pos[name]
        ax.text(x, y, text, ha="center", va="center", fontsize=10, zorder=3,
                bbox=dict(boxstyle="round,pad=0.25", fc="white", ec="none"))
    span = max((np.hypot(*np.subtract(pos[b.head], pos[b.tail])) for b in graph.bonds),
               default=1.0)
    size = 0.08 * max(span, 1e-9)
    for b in graph.bonds:
        p0, p1 = np.asarray(pos[b.tail], float), np.asarray(pos[b.head], float)
        d = p1 - p0
        length = float(np.hypot(*d)) or 1.0
        t = d / length
        nrm = np.array([-t[1], t[0]])
        a = p0 + t * min(_clearance(labels[b.tail], t), 0.4 * length)   # room for
        z = p1 - t * min(_clearance(labels[b.head], t), 0.4 * length)   # the labels
        ax.plot([a[0], z[0]], [a[1], z[1]], color="k", lw=1.2)
        # half-arrow at the head, on the left side of the bond
        barb = z - t * size + nrm * size * 0.7
        ax.plot([z[0], barb[0]], [z[1], barb[1]], color="k", lw=1.2)
        # causal stroke: perpendicular at the end that receives the effort
        end = z if causality.effort_to.get(b.name) == b.head else a
        s0, s1 = end + nrm * size * 0.8, end - nrm * size * 0.8
        ax.plot([s0[0], s1[0]], [s0[1], s1[1]], color="tab:red", lw=2.0)
        mid = (a + z) / 2 - nrm * size * 0.9
        tag = b.name if getattr(b, "size", 1) == 1 else f"{b.name} [{b.size}]"
        ax.text(mid[0], mid[1], tag, fontsize=7, color="0.35", ha="center",
                va="center")
    ax.set_aspect("equal", adjustable="datalim")
    ax.axis("off")
    ax.set_title(f"bond graph {getattr(graph, 'name', '')} (red: causal strokes)",
                 fontsize=10)
    ax.margins(0.15)
    if path is not None:
        save_figure(fig, path)
    return fig
