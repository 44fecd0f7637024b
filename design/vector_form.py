"""The vector form of a frozen parameter dataclass, written once for every system.

CasADi wants a design's numbers as one column; hyde's parameter classes keep them as named
fields.  :class:`VectorForm` is the bridge: a mixin without fields, so a frozen dataclass may
inherit it, whose field order is the order of the vector.
"""
from __future__ import annotations

from dataclasses import fields, replace
from typing import TypeVar

_V = TypeVar("_V", bound="VectorForm")


class VectorForm:
    """names() / to_list() / from_vector() / with_values() of a frozen dataclass (house style)."""

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Field names in declaration order: the order of the vector form (``to_list``, ``from_vector``)."""
        return tuple(f.name for f in fields(cls))

    def to_list(self) -> list:
        """Field values in ``names()`` order; numbers or CasADi symbols, as stored."""
        return [getattr(self, n) for n in self.names()]

    @classmethod
    def from_vector(cls: type[_V], vec) -> _V:
        """Instance from a vector (list, numpy array or CasADi column) in ``names()`` order."""
        return cls(*[vec[i] for i in range(len(cls.names()))])

    def with_values(self: _V, **values) -> _V:
        """Copy with the given fields replaced (``dataclasses.replace``: the class's checks run on the copy)."""
        return replace(self, **values)
