"""Warning categories of reliefkit: what it did to an input, and names it will drop.

Library code warns through :mod:`warnings` (never prints); the command line shows each warning as
one line on stderr (``reliefkit: note: …`` for a :class:`Note`, ``reliefkit: warning: …`` for
the others).
"""

from __future__ import annotations

import warnings


class Note(UserWarning):
    """Something reliefkit did to an input that the caller should know (a rescaled map)."""


class Deprecated(FutureWarning):
    """A name or option that still works but will be removed; the message names the new one."""


def note(message: str, *, stacklevel: int = 3) -> None:
    """Warn with a :class:`Note`."""
    warnings.warn(message, Note, stacklevel=stacklevel)


def deprecated(message: str, *, stacklevel: int = 3) -> None:
    """Warn with a :class:`Deprecated`."""
    warnings.warn(message, Deprecated, stacklevel=stacklevel)
