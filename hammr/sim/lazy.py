"""A module imported at its first use rather than when the importing module loads.

The simulator's IK library (mink, with its QP solvers) takes a noticeable part of a process's
start-up; a server that starts and answers its first calls before any task is laid out need not
wait for it. This is the standard library's recipe (:class:`importlib.util.LazyLoader`).
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType

__all__ = ["lazy_module"]


def lazy_module(name: str) -> ModuleType:
    """Module ``name``, executed at its first attribute access (at once if already imported).

    Raises:
        ModuleNotFoundError: ``name`` is not installed (said now, not at first use).
    """
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"No module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    return module
