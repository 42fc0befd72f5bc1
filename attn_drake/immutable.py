"""A mixin for frozen value types that are passed through Drake abstract ports and state.

Drake deep-copies every abstract state value on each unrestricted update and copies output
values it caches. Our message types are frozen dataclasses that nobody mutates, so a copy can
be the value itself: this makes the 10 ms cycle several times cheaper.
"""


class Immutable:
    """Copies of an instance are the instance itself (it must never be mutated)."""

    __slots__ = ()

    def __copy__(self):
        return self

    def __deepcopy__(self, memo):
        return self
