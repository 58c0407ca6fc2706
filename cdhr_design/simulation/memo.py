"""Functions built once per model object: the steps, integrators, period maps and output
maps of a System, reused while the same System (and controller) is asked for again."""

from __future__ import annotations

from collections.abc import Callable, Hashable
from typing import Any

__all__ = ["ModelMemo"]


class ModelMemo:
    """Values keyed by the identity of live objects (a System, a controller) and further
    key parts.  The objects are kept beside the value, so an ``id`` reused after one is
    gone never returns another object's value; the memo is emptied once it holds
    ``limit`` values (the functions are cheap to rebuild, unbounded growth is not)."""

    def __init__(self, limit: int = 32):
        self.limit = int(limit)
        self._items: dict[tuple, tuple[tuple, Any]] = {}

    def get(self, owners: tuple, key: Hashable, build: Callable[[], Any]) -> Any:
        """The value for ``owners`` (objects, by identity) and ``key``; ``build()`` makes
        it the first time."""
        k = (tuple(id(o) for o in owners), key)
        hit = self._items.get(k)
        if hit is not None and all(a is b for a, b in zip(hit[0], owners, strict=True)):
            return hit[1]
        value = build()
        if len(self._items) >= self.limit:
            self._items.clear()
        self._items[k] = (owners, value)
        return value

    def clear(self) -> None:
        """Forget every value."""
        self._items.clear()
