"""numba's cache of srlvic's kernels goes stale with none of its sources (srlvic.numba_cache).

The behavioural test builds two tiny modules, the second caching a function that inlines a kernel
of the first, and edits only the first: with numba's own stamp (each function's own file) the
second still answers from its stale cache; with the package stamp it recompiles.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from srlvic import numba_cache

KERNEL = "import numba\n\n@numba.njit(inline='always')\ndef k():\n    return {value}\n"
CALLER = "import numba\nimport kern\n\n@numba.njit(cache=True)\ndef f():\n    return kern.k()\n"
RUN = textwrap.dedent(
    """
    import sys
    from pathlib import Path
    sys.path.insert(0, sys.argv[1])
    from srlvic import numba_cache
    if sys.argv[2] == "stamp":
        numba_cache.PACKAGE_DIR = Path(sys.argv[1]).resolve()
    import caller
    print(caller.f())
    """
)


def _answer(folder: Path, mode: str, cache: Path) -> int:
    env = {**os.environ, "NUMBA_CACHE_DIR": str(cache)}
    out = subprocess.run(
        [sys.executable, "-c", RUN, str(folder), mode],
        capture_output=True, text=True, env=env, check=True, timeout=300,
    )  # fmt: skip
    return int(out.stdout.strip().splitlines()[-1])


@pytest.mark.parametrize(("mode", "after_edit"), [("numba", 1), ("stamp", 2)])
def test_editing_an_inlined_kernel_recompiles_its_caller(tmp_path, mode, after_edit):
    """Only the kernel's file changes; the caller's cached code must follow it."""
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "kern.py").write_text(KERNEL.format(value=1))
    (pkg / "caller.py").write_text(CALLER)
    cache = tmp_path / "cache"
    assert _answer(pkg, mode, cache) == 1
    assert _answer(pkg, mode, cache) == 1  # from the cache
    (pkg / "kern.py").write_text(KERNEL.format(value=2))
    # numba's own stamp keeps the stale answer (the fault this module mends); the package's not
    assert _answer(pkg, mode, cache) == after_edit


def test_srlvic_functions_carry_the_package_stamp():
    from srlvic.sim import kernel

    assert numba_cache.INSTALLED
    locator = kernel.plant_steps._cache._impl._locator
    assert locator.get_source_stamp() == numba_cache.kernel_sources_stamp()


def test_the_stamp_follows_every_compiled_source_and_nothing_else(tmp_path):
    (tmp_path / "sub").mkdir()
    kern = tmp_path / "sub" / "kern.py"
    plain = tmp_path / "plain.py"
    kern.write_text("import numba\n")
    plain.write_text('"""mentions numba but does not import it"""\n')
    before = numba_cache.sources_hash(tmp_path)
    assert numba_cache.compiled_sources(tmp_path) == [kern]
    plain.write_text('"""edited"""\n')
    assert numba_cache.sources_hash(tmp_path) == before
    kern.write_text("import numba  # edited\n")
    assert numba_cache.sources_hash(tmp_path) != before


def test_every_module_that_caches_a_kernel_installs_the_stamp_first():
    """A module decorating ``cache=True`` before the stamp is installed would keep numba's own
    stamp: each such module imports srlvic.numba_cache."""
    missing = []
    for path in sorted(numba_cache.PACKAGE_DIR.rglob("*.py")):
        text = path.read_text(encoding="utf-8")
        if path.name != "numba_cache.py" and re.search(r"cache\s*=\s*True", text):
            if "from srlvic import numba_cache" not in text:
                missing.append(str(path.relative_to(numba_cache.PACKAGE_DIR)))
    assert missing == []
