"""Every name a module of srlvic lists in ``__all__`` exists in it (``from m import *`` and
the documented API; a name listed but not imported broke ``srlvic.experiment.bench``'s
``default_prepared``, which ``benchmarks/`` uses)."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import srlvic

MODULES = sorted(
    m.name for m in pkgutil.walk_packages(srlvic.__path__, "srlvic.") if ".__main__" not in m.name
)


@pytest.mark.parametrize("name", MODULES)
def test_all_names_exist(name: str) -> None:
    module = importlib.import_module(name)
    missing = [n for n in getattr(module, "__all__", ()) if not hasattr(module, n)]
    assert not missing, f"{name}.__all__ lists {missing}, which the module does not define"
