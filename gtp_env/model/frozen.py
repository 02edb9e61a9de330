"""Fast construction of the frozen dataclasses the environment builds at every step.

A frozen dataclass's ``__init__`` sets each field with ``object.__setattr__``, one
call per field: :class:`gtp_env.model.scene.Scene`, ``VehicleState`` and
:class:`gtp_env.model.paths.PathBatch`, built several times per one-shot step, cost
more in their ``__init__`` than in their arithmetic. :func:`frozen` fills the
instance's ``__dict__`` at once instead: the same object (equality, hash,
repr, pickling and immutability are the class's own).
"""

from __future__ import annotations

from typing import Any, TypeVar

T = TypeVar("T")

_new = object.__new__


def frozen(cls: type[T], **fields: Any) -> T:
    """``cls(**fields)`` without its ``__init__``, for a frozen dataclass with every field
    given (defaults are not filled in) and no ``__post_init__`` or ``__slots__``."""
    obj = _new(cls)
    obj.__dict__.update(fields)
    return obj
