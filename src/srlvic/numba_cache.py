"""numba's on-disk cache, invalidated when any of srlvic's compiled sources changes.

numba keys a cached function on its own source file: a function that inlines (or calls) a kernel
of another file keeps its cached machine code when only that other file changes, and then runs
the old kernel without a word (the Python reference runs the same stale kernel, so comparing the
two does not show it). Every module of srlvic that caches a compiled function imports this module
first; importing it gives numba's source-file locators a stamp of **all** of srlvic's compiled
sources (:func:`kernel_sources_stamp`) for srlvic's files, so that editing any of them recompiles
every cached srlvic function, as a fresh install does. Other packages' caches are untouched, and
numba's own choice of cache folder (``NUMBA_CACHE_DIR``, ``__pycache__``, the user's cache) is
kept.
"""

from __future__ import annotations

import functools
import hashlib
import re
from pathlib import Path
from typing import Any

PACKAGE_DIR = Path(__file__).resolve().parent
"""The folder of the srlvic package."""
SELF = Path(__file__).name

IMPORTS_NUMBA = re.compile(r"^\s*(import numba|from numba)\b", re.MULTILINE)
"""Sources that import numba are hashed into the stamp (every module that compiles anything)."""


def compiled_sources(root: Path | None = None) -> list[Path]:
    """The ``.py`` files under ``root`` (``None``: :data:`PACKAGE_DIR`) that import numba, in a
    fixed order (not this module: it compiles nothing)."""
    root = PACKAGE_DIR if root is None else root
    return sorted(
        p
        for p in root.rglob("*.py")
        if p.name != SELF and IMPORTS_NUMBA.search(p.read_text(encoding="utf-8"))
    )


def sources_hash(root: Path | None = None) -> str:
    """SHA-256 over the relative paths and bytes of :func:`compiled_sources` of ``root``
    (``None``: :data:`PACKAGE_DIR`)."""
    root = PACKAGE_DIR if root is None else root
    h = hashlib.sha256()
    for p in compiled_sources(root):
        h.update(p.relative_to(root).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()


@functools.cache
def kernel_sources_stamp() -> tuple[str, str]:
    """The cache stamp of every srlvic function (computed once per process)."""
    return ("srlvic-compiled-sources", sources_hash())


def _in_package(path: str) -> bool:
    try:
        return Path(path).resolve().is_relative_to(PACKAGE_DIR)
    except OSError:
        return False


class _PackageStamp:
    """Mixin for numba's source-file locators: srlvic's files get :func:`kernel_sources_stamp`."""

    _py_file: str

    def get_source_stamp(self) -> Any:
        if _in_package(self._py_file):
            return kernel_sources_stamp()
        return super().get_source_stamp()  # type: ignore[misc]


def install() -> bool:
    """Give numba's source-file locators the package stamp (idempotent); ``False`` when this
    numba has no such locators (then each function's own file is its stamp, as before)."""
    from numba.core import caching

    impl = getattr(caching, "CacheImpl", None) or getattr(caching, "_CacheImpl", None)
    mixin = getattr(caching, "_SourceFileBackedLocatorMixin", None)
    if impl is None or mixin is None or not hasattr(impl, "_locator_classes"):
        return False
    classes = []
    for cls in impl._locator_classes:
        if issubclass(cls, mixin) and not issubclass(cls, _PackageStamp):
            cls = type(cls.__name__, (_PackageStamp, cls), {"__module__": __name__})
        classes.append(cls)
    impl._locator_classes = classes
    return True


INSTALLED = install()
"""Whether the package stamp is in use (see :func:`install`)."""

__all__ = ["INSTALLED", "compiled_sources", "install", "kernel_sources_stamp", "sources_hash"]
