"""Where a command writes: an output folder checked before any work, so a place that cannot take files costs nothing.

A command's folder (a report, a sweep's store and charts) is written to,
its parent holds the lock and the staged copy beside it
(:mod:`hybrid.report.report_set`), and the missing folders between are
made. :func:`writable_folder` finds out, before the analysis runs, whether
all of that can happen: nothing in the path is a file, and a probe folder
can be made (and is removed at once) where the writes will go. It asks the
file system rather than reading permission bits, which say nothing of
/proc, a read-only mount or root. What the check cannot foresee (the disk
filling up on the way) :func:`writing` turns into one line.
"""

import tempfile
from contextlib import contextmanager
from pathlib import Path

from ..core.errors import HybridError


def writable_folder(out):
    """``out`` as a Path, if a command can make it (or write into it) and write beside it; else a one-line error naming it."""
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise HybridError(f"out {folder}: exists and is not a folder; choose another", fields=("out",))
    base = _nearest_existing(folder.parent)
    if not base.is_dir():
        raise HybridError(f"out {folder}: {base} is a file, not a folder; choose another", fields=("out",))
    for place in (base, folder) if folder.is_dir() else (base,):
        _probe(folder, place)
    return folder


def _nearest_existing(path):
    """``path``, or the nearest of its parents that exists (the working folder's ``.`` at worst)."""
    path = Path(path)
    while not path.exists() and path != path.parent:
        path = path.parent
    return path


def _probe(folder, place):
    """Make an empty folder in ``place`` and remove it: the file system's own answer to whether writes there will land."""
    try:
        Path(tempfile.mkdtemp(prefix=".hybrid-probe-", dir=place)).rmdir()
    except OSError as err:
        raise HybridError(f"out {folder}: cannot write in {place} ({err.strerror or err}); choose another", fields=("out",)) from None


@contextmanager
def writing(folder, what):
    """A block that writes ``what`` into ``folder``: a write that fails (a full disk) is one line naming both."""
    try:
        yield
    except OSError as err:
        raise HybridError(f"out {folder}: cannot write {what}: {err.strerror or err}", fields=("out",)) from None
