"""Atomic file writes: a report file is either complete or absent.

Every report file is first written to a temporary file in the same folder and
then renamed over its destination with :func:`os.replace`, which is atomic on
POSIX and Windows when both paths are on the same file system. An
interrupted run therefore leaves the previous file (or no file) behind, never
a truncated one.
"""

from __future__ import annotations

import os
import secrets
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

TOKEN_HEX = 16  # hex digits of a temp file's random token


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path that replaces ``path`` if the block succeeds.

    The temporary file lies in the destination's folder (created if needed)
    and keeps the destination's extension, so writers that pick a format from
    the file name still work. If the block raises, the temporary file is
    removed and ``path`` is left untouched.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    temp = _reserve_temp(target)
    try:
        yield temp
        os.replace(temp, target)
    except BaseException:
        # BaseException: Ctrl-C must not leave a stray temp file either.
        temp.unlink(missing_ok=True)
        raise


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as temp:
        with open(temp, "wb") as handle:
            handle.write(data)
            handle.flush()
            # Data must be on disk before the rename, or a crash could leave
            # the new name pointing at an empty file.
            os.fsync(handle.fileno())


def atomic_write_text(path: str | os.PathLike, text: str, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically, without newline translation."""
    atomic_write_bytes(path, text.encode(encoding))


def remove_temps(folder: str | os.PathLike) -> None:
    """Remove the temp files atomic writes left in ``folder``: a writer killed mid-write cannot.

    Only a writer that holds ``folder`` (so that no other is writing there)
    may call it; a temp file is named only as :func:`_reserve_temp` names
    one, so no other file goes.
    """
    for temp in Path(folder).glob(f".*.{'[0-9a-f]' * TOKEN_HEX}.tmp*"):
        temp.unlink(missing_ok=True)


def _reserve_temp(target: Path) -> Path:
    """Create an empty, uniquely named hidden file next to ``target``."""
    temp = target.with_name(f".{target.stem}.{secrets.token_hex(TOKEN_HEX // 2)}.tmp{target.suffix}")
    # O_EXCL: never adopt someone else's file; mode 0o666 lets the umask
    # decide permissions, as for any ordinarily created file.
    fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
    os.close(fd)
    return temp
