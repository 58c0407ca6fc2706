"""simulation.memo.ModelMemo: one value per live object and key, never another's."""

from __future__ import annotations

from cdhr_design.simulation.memo import ModelMemo


class _Model:
    pass


def test_one_build_per_object_and_key_and_a_bounded_size():
    memo, builds = ModelMemo(limit=3), []

    def build(tag):
        builds.append(tag)
        return tag

    a, b = _Model(), _Model()
    assert memo.get((a,), 1, lambda: build("a1")) == "a1"
    assert memo.get((a,), 1, lambda: build("again")) == "a1"         # kept
    assert memo.get((b,), 1, lambda: build("b1")) == "b1"            # another object
    assert memo.get((a, b), 1, lambda: build("ab1")) == "ab1"        # another pair
    assert builds == ["a1", "b1", "ab1"]
    assert memo.get((a,), 2, lambda: build("a2")) == "a2"            # full: emptied first
    assert memo.get((b,), 1, lambda: build("b1 again")) == "b1 again"
    memo.clear()
    assert memo.get((a,), 2, lambda: build("a2 again")) == "a2 again"


def test_an_id_reused_by_a_new_object_is_not_the_old_objects_value():
    """The object is kept beside its value: a new object with the same id (the old one
    collected) gets its own build."""
    memo = ModelMemo()
    first = _Model()
    memo.get((first,), "k", lambda: "first")
    key = (tuple(id(o) for o in (first,)), "k")
    impostor = _Model()
    memo._items[key] = ((impostor,), "first")       # as if first's id had been reused
    assert memo.get((first,), "k", lambda: "rebuilt") == "rebuilt"
