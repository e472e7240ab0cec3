"""The package itself: light import, doctests, the benchmark script."""

from __future__ import annotations

import doctest
import subprocess
import sys

import pytest

import scaffolding
import scaffolding.envs
import scaffolding.infotheory
import scaffolding.tactile
import scaffolding.vector


def test_import_loads_neither_torch_nor_ray() -> None:
    code = (
        "import sys, scaffolding, gymnasium as g; g.make('scaffolding/SingleObject-v0'); "
        "import scaffolding.experiments._executor; "
        "print('torch' in sys.modules, 'ray' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False False"


@pytest.mark.parametrize(
    "module",
    [
        scaffolding,
        scaffolding.envs,
        scaffolding.vector,
        scaffolding.infotheory,
        scaffolding.tactile,
    ],
)
def test_doctests(module: object) -> None:
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)  # type: ignore[arg-type]
    assert result.failed == 0
    if module is not scaffolding:
        assert result.attempted > 0


def test_bench_runs() -> None:
    from scaffolding import bench

    rates = bench.measure(sizes=(1, 2), steps=5, repeat=1)
    assert set(rates) == {1, 2}
    assert all(rate > 0 for row in rates.values() for rate in row.values())
    rust, python = bench.single_step_overhead(steps=200, repeat=1)
    assert rust > 0 and python > 0
