"""Write files atomically: a reader never sees a half-written output, and a failure leaves none.

Errors name the file asked for, never the temporary one beside it: a writer's ``OSError`` on
the temporary path is raised again as the same error on the target.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path


def _on_target(error: OSError, target: Path, tmp: Path | None) -> OSError:
    """``error`` as it reads for ``target`` (its file name and any mention of ``tmp`` swapped)."""
    if not error.strerror:
        text = str(error)
        if tmp is not None:
            text = text.replace(str(tmp), str(target))
        return type(error)(f"cannot write {target}: {text}")
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        reason = f"folder {str(folder)!r} does not exist"
    else:
        reason = error.strerror
    return type(error)(error.errno, f"cannot write {target}: {reason}")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike[str], *, suffix: str | None = None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` only if the block succeeds.

    ``suffix`` (default: ``path``'s own) keeps writers that choose a format by extension working.
    An ``OSError`` (a missing or read-only folder, a full disk) names ``path``, not the
    temporary file.
    """
    target = Path(path)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=suffix or target.suffix,
                                   dir=target.parent)
    except OSError as error:
        raise _on_target(error, target, None) from None
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        try:
            yield tmp_path
            # mkstemp creates the file 0600; give the output the permissions a plain open() would
            os.chmod(tmp_path, 0o666 & ~_umask())
            os.replace(tmp_path, target)
        except OSError as error:
            if error.filename is None and str(tmp_path) not in str(error):
                raise
            raise _on_target(error, target, tmp_path) from None
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes(path: str | os.PathLike[str], data: bytes) -> None:
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)


def write_text(path: str | os.PathLike[str], text: str) -> None:
    write_bytes(path, text.encode("utf-8"))
