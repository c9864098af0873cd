"""A report folder is a set: it holds one run's complete report or the previous one, never a mix.

:func:`hold` takes an advisory lock beside the folder for the whole run (a
second run into it is refused with one line; the kernel drops the lock when a
process ends, however it ends; :func:`exclusive`) and repairs what a killed
run may have left: a staged folder is removed, a swapped-out report whose new
one never landed is put back. A run leaves no lock file, and one that fails
before its report is written leaves no folder it made either: nothing. :func:`publish` writes a report into a fresh staged folder,
carries over what belongs to the folder but not to a run (a sweep's records
and charts, hard-linked), records the report's files in ``manifest.json``,
and swaps the staged folder in: two renames, with the repair above covering
a kill between them.
"""

import json
import os
import secrets
import shutil
from contextlib import contextmanager
from pathlib import Path

from ..core.errors import HybridError
from .atomic import atomic_write_text

MANIFEST = "manifest.json"
# What a sweep leaves in a report folder: kept when an analysis replaces the report.
SWEEP_PRODUCTS = ("sweep", "pareto.csv", "pareto.json", "pareto_*.png", "pareto_*.svg")


def _sibling(out, kind, token="*"):
    return out.parent / f".{out.name}.{kind}-{token}"


@contextmanager
def hold(out):
    """Hold the report folder ``out`` for one run (see the module docstring)."""
    out = Path(out)
    busy = HybridError(f"out {out}: another hybrid run is writing this report; wait for it or write to another folder", fields=("out",))
    with made(out.parent), exclusive(out.parent / f".{out.name}.lock", busy):
        _repair(out)
        yield out


@contextmanager
def made(folder):
    """``folder`` made, with the folders above it that are missing; those it made are removed after the block where they are still empty."""
    folder = Path(folder)
    missing = [path for path in (folder, *folder.parents) if not path.exists()]
    folder.mkdir(parents=True, exist_ok=True)
    try:
        yield folder
    finally:
        for path in missing:  # deepest first; one a report (or another run) went into stays
            try:
                path.rmdir()
            except OSError:
                break


@contextmanager
def exclusive(path, busy):
    """An advisory lock on the file ``path`` for the block, ``busy`` (a HybridError) raised where another process holds it.

    The kernel drops a ``flock`` when its process ends, however it ends, so a
    killed run never leaves the lock held; the file is removed at the end of
    the block, while still locked, so a run leaves none. A run that opened the
    file before it was removed takes the lock on a file no longer there: it
    finds ``path`` naming another file (or none) and opens ``path`` again.
    """
    import fcntl

    while True:
        lock = open(path, "a")
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            lock.close()
            raise busy from None
        if _names(path, lock):
            break
        lock.close()
    try:
        yield
    finally:
        Path(path).unlink(missing_ok=True)
        lock.close()


def _names(path, handle):
    """Whether ``path`` still names the file open as ``handle``."""
    try:
        return os.path.samestat(os.stat(path), os.fstat(handle.fileno()))
    except FileNotFoundError:
        return False


def _repair(out):
    for staged in out.parent.glob(_sibling(out, "new").name):
        shutil.rmtree(staged, ignore_errors=True)
    old = sorted(out.parent.glob(_sibling(out, "old").name))
    if old and not out.exists():
        old[-1].rename(out)  # killed between the two renames: the previous report comes back
        old = old[:-1]
    for stale in old:
        shutil.rmtree(stale, ignore_errors=True)


def publish(out, write):
    """``write(staged_folder)`` the report (returns its files), then swap it in for ``out``; the files, in ``out``."""
    out = Path(out)
    token = secrets.token_hex(4)
    staged = _sibling(out, "new", token)
    staged.mkdir()
    try:
        written = [Path(path).name for path in write(staged)]
        atomic_write_text(staged / MANIFEST, json.dumps({"files": sorted(written)}, indent=2) + "\n")
        if out.exists():
            _carry_over(out, staged)
    except BaseException:  # a full disk, a Ctrl-C: the previous report stays, with nothing half-made beside it
        shutil.rmtree(staged, ignore_errors=True)
        raise
    if out.exists():
        old = _sibling(out, "old", token)
        out.rename(old)
        staged.rename(out)
        shutil.rmtree(old, ignore_errors=True)
    else:
        staged.rename(out)
    return [out / name for name in written]


def _carry_over(out, staged):
    for pattern in SWEEP_PRODUCTS:
        for path in out.glob(pattern):
            target = staged / path.name
            if path.is_dir():
                shutil.copytree(path, target, copy_function=os.link)
            elif not target.exists():
                os.link(path, target)
