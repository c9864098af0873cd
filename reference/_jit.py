"""``njit`` that imports numba when a kernel is first called, not when its module is imported.

Importing numba costs about 0.3 s (more on a loaded machine), which every
command that imports ``reference`` paid, though most (``hybrid --help``,
``plan``, a script that only loads a scene) run no kernel. A function
decorated with :func:`njit` here stays a plain Python function wrapped in
a :class:`LazyKernel` until its first call; that call imports numba and
turns every lazy kernel of the module it was defined in (and those it
imported from other modules) into numba dispatchers, with the options
given, replacing the module's globals, so compiled callers find their
callees as dispatchers, as with ``numba.njit`` itself; a compiled
function elsewhere that holds a lazy kernel (``from reference.replicates
import turn`` in a test) finds it too, as numba types an object by its
``_numba_type_``, which the wrapper forwards to the dispatcher. The dispatchers
compile and cache (``cache=True``) exactly as if decorated at import: same
function, file and line, so the same entries in numba's cache.
"""

from __future__ import annotations

import functools
import threading

__all__ = ["LazyKernel", "njit"]

_LOCK = threading.RLock()  # a kernel may be first called from several worker threads at once


class LazyKernel:
    """A function ``numba.njit(**options)`` turns into a dispatcher on first use; calls and attributes go to the dispatcher."""

    def __init__(self, function, options):
        self.py_func, self.options, self._dispatcher = function, options, None
        functools.update_wrapper(self, function)

    def dispatcher(self):
        """The numba dispatcher (numba imported, and this kernel's module and its kernels' modules made dispatchers, on first use)."""
        if self._dispatcher is None:
            with _LOCK:
                if self._dispatcher is None:
                    _materialise(self.py_func.__globals__)
        return self._dispatcher

    def __call__(self, *args, **kwargs):
        return self.dispatcher()(*args, **kwargs)

    def __getattr__(self, name):  # signatures, py_func of the dispatcher, ...
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(self.dispatcher(), name)

    def __repr__(self):
        state = "compiled on use" if self._dispatcher is None else repr(self._dispatcher)
        return f"<LazyKernel {self.__module__}.{self.__qualname__}: {state}>"


def njit(*args, **options):
    """As ``numba.njit(**options)`` (keyword options only, or bare ``@njit``), numba imported on the kernel's first call."""
    if args and callable(args[0]) and len(args) == 1 and not options:
        return LazyKernel(args[0], {})
    if args:
        raise TypeError("reference._jit.njit takes keyword options only (no signatures: the kernels compile on use)")
    return lambda function: LazyKernel(function, options)


def _materialise(namespace: dict) -> None:
    """Every lazy kernel in a module's ``namespace`` made a dispatcher, and the module's globals pointed at them (callers compiled later find dispatchers)."""
    import numba

    for name, value in list(namespace.items()):
        if not isinstance(value, LazyKernel):
            continue
        if value.py_func.__globals__ is not namespace:  # imported from another module: that module's kernels first
            if value._dispatcher is None:
                _materialise(value.py_func.__globals__)
        elif value._dispatcher is None:
            value._dispatcher = numba.njit(**value.options)(value.py_func)
        namespace[name] = value._dispatcher
