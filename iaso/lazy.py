"""Stand-ins for modules a process would import but not use (`defer`), and the real ones
when something does use them (`real`).

MediaPipe's Python package imports matplotlib (for drawing helpers) and its whole Tasks
API when it is imported; a take uses neither, and their imports cost 0.6-1.1 s of CPU on
the 2-core development machine, spent by the interpreter while the take starts. A stand-in
module takes each one's place in `sys.modules`; the first attribute anyone reads of it
imports the real module and hands the attribute on (``plt.subplots()`` works through the
stand-in ``plt`` MediaPipe holds).

A submodule import through a stand-in package (``from matplotlib.figure import Figure``)
also brings the real package, but the import system has by then decided to load that
submodule itself: if the real package's own initialisation imported it too, it is loaded
twice. Code here that imports from a deferred package therefore calls `real` first (the
TUG report, the Tasks API for ``--task-model``).
"""

from __future__ import annotations

import importlib
import sys
import threading
import types

_LOCK = threading.RLock()


class Deferred(types.ModuleType):
    """Stands in for module ``name`` in `sys.modules` until an attribute of it is used."""

    def __getattr__(self, name: str):
        if name.startswith("__") and name != "__path__":
            raise AttributeError(name)
        return getattr(real(self.__name__), name)


def defer(*names: str) -> None:
    """Put stand-ins in the places of modules ``names`` (packages before their submodules,
    e.g. ``"matplotlib", "matplotlib.pyplot"``) that are not imported yet; a stand-in
    submodule is also an attribute of its stand-in package, as an import binds it."""
    with _LOCK:
        for name in names:
            if name in sys.modules:
                continue
            stand_in = Deferred(name)
            sys.modules[name] = stand_in
            parent, _, child = name.rpartition(".")
            if isinstance(sys.modules.get(parent), Deferred):
                setattr(sys.modules[parent], child, stand_in)


def is_deferred(name: str) -> bool:
    """Module ``name`` is a stand-in now."""
    return isinstance(sys.modules.get(name), Deferred)


def real(name: str) -> types.ModuleType:
    """The real module ``name``, imported now if a stand-in held its place (the stand-ins
    of its package and of its submodules are removed first, so that one import brings
    them all in the order the package itself imports them). Names other modules bound to
    those stand-ins (MediaPipe's ``mediapipe.tasks``, its drawing helpers' ``plt``) are
    bound to the real modules."""
    with _LOCK:
        root = name.partition(".")[0]
        gone = {k: m for k, m in sys.modules.items()
                if isinstance(m, Deferred) and (k == root or k.startswith(root + "."))}
        if not gone:
            return importlib.import_module(name)
        ids = {id(m): k for k, m in gone.items()}
        bound = [(space, attr, ids[id(value)]) for space in _namespaces()
                 for attr, value in list(space.items()) if id(value) in ids]
        for key in gone:
            del sys.modules[key]
        module = importlib.import_module(name)
        for key in gone:
            importlib.import_module(key)
        for space, attr, key in bound:  # as they were bound, not as the imports rebound them
            space[attr] = sys.modules[key]
        return module


def _namespaces() -> list[dict]:
    out = []
    for holder in list(sys.modules.values()):
        space = getattr(holder, "__dict__", None) if not isinstance(holder, Deferred) else None
        if isinstance(space, dict):
            out.append(space)
    return out
