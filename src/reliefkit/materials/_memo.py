"""An in-memory cache of what is built from a height field, keyed by its content."""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from typing import Generic, TypeVar

from .field import HeightField

T = TypeVar("T")


class FieldMemo(Generic[T]):
    """The last ``size`` values built from fields, by :attr:`HeightField.content_hash`
    (least recently used out first); safe across threads."""

    def __init__(self, size: int = 8) -> None:
        self.size = size
        self._values: OrderedDict[str, T] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, field: HeightField, build: Callable[[HeightField], T]) -> tuple[T, bool]:
        """``(value, cached)``: the value built from ``field`` before, else ``build(field)``
        (built outside the lock, so other fields are served meanwhile)."""
        key = field.content_hash
        with self._lock:
            if key in self._values:
                self._values.move_to_end(key)
                return self._values[key], True
        value = build(field)
        with self._lock:
            self._values[key] = value
            while len(self._values) > self.size:
                self._values.popitem(last=False)
        return value, False
