"""Every default of a Rust table and of the search is written once, in Rust: the flags of
``python -m scaffolding.experiments table-9``, ``table-10`` and ``tune-linear`` (and the keyword
arguments of :func:`scaffolding.infotheory.rank_actions`) read theirs from the extension, and
the command-line tool's ``scaffolding experiment table-9/10``, ``tune-linear`` and
``rank-actions`` show the same ones in their ``--help``."""

from __future__ import annotations

import dataclasses
import inspect
import os
import pickle
import re
import subprocess
from pathlib import Path
from typing import Any

import pytest

from scaffolding import _native, infotheory
from scaffolding.experiments.linear import table_9, table_10, tune_linear

ROOT = Path(__file__).resolve().parents[2]
#: The command-line tool, as the Rust tests of scripts/test build it.
BINARY = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target")) / "ci" / "scaffolding"


def cli_defaults(*command: str) -> dict[str, str]:
    """Each flag of ``scaffolding COMMAND --help`` that shows a default, with its text."""
    if not BINARY.exists():
        missing = f"no {BINARY} (cargo build --profile ci builds it)"
        if os.environ.get("CI"):  # scripts/test builds it before the Python tests
            pytest.fail(missing)
        pytest.skip(missing)
    shown = subprocess.run(
        [str(BINARY), *command, "--help"], capture_output=True, text=True, check=True
    ).stdout
    defaults, flag = {}, None
    for line in shown.splitlines():
        named = re.match(r"\s+(?:-\w, )?--([\w-]+)", line)
        if named:
            flag = named.group(1)
        found = re.search(r"\[default: ([^\]]*)\]|\(default: (\d+)\)", line)
        if flag is not None and found:
            defaults[flag] = found.group(1) or found.group(2)
    return defaults


def shown(value: Any) -> str:
    """A default as the command-line tool shows it: lists comma-separated."""
    if isinstance(value, list | tuple):
        return ",".join(map(str, value))
    return str(value)


def same(cli: str, value: Any) -> bool:
    if isinstance(value, float):
        return float(cli) == value
    return cli == shown(value)


@pytest.mark.parametrize(
    ("command", "settings", "flags", "renamed", "no_default"),
    [
        (["experiment", "table-9"], _native.Table9Config, table_9.TableArgs, {}, {"frames"}),
        (
            ["experiment", "table-10"],
            _native.Table10Config,
            table_10.TableArgs,
            {"n_sources": "n_source"},
            {"strategies"},
        ),
        (
            ["tune-linear"],
            _native.TuneConfig,
            tune_linear.SearchArgs,
            {},
            {"no_mask", "contact_reward", "start"},
        ),
    ],
)
def test_a_tables_defaults_are_the_extensions_and_the_clis(
    command: list[str],
    settings: type[Any],
    flags: type[Any],
    renamed: dict[str, str],
    no_default: set[str],
) -> None:
    defaults = settings().arguments()
    python = {f.name: f.default for f in dataclasses.fields(flags)}
    cli = cli_defaults(*command)
    for name, value in defaults.items():
        field = renamed.get(name, name)
        # The Python flag's default is the extension's (a list as the flag's comma-separated
        # text).
        assert field in python, name
        assert python[field] == (shown(value) if isinstance(value, list) else value), name
        flag = field.replace("_", "-")
        if name in no_default:
            assert flag not in cli, name  # the CLI's help says what its default is in words
            continue
        assert flag in cli, f"scaffolding {' '.join(command)} --help shows no default of --{flag}"
        assert same(cli[flag], value), (flag, cli[flag], value)


def test_the_rankings_defaults_are_the_extensions_and_rank_actions() -> None:
    signature = inspect.signature(infotheory.rank_actions).parameters
    cli = cli_defaults("rank-actions")
    for name, value in _native.RANKING_DEFAULTS.items():
        default = signature[name].default
        assert (list(default) if isinstance(default, tuple) else default) == value, name
        flag = name.replace("_", "-")
        if flag in cli:
            assert same(cli[flag], value), (flag, cli[flag], value)
    assert {"cells", "samples", "transitions", "repeats", "estimator", "unit"} <= set(cli)


@pytest.mark.parametrize(
    "settings",
    [
        _native.Table9Config(frames=["world"], reprs=["rbf"], mi_repeats=0, steps=100),
        _native.Table10Config(learner="rbf", n_sources=[3], metrics=["cos"], runs=2),
        _native.TuneConfig(frame="world", repr="rbf", trials=2, start="tuned", outside_max=11.0),
    ],
)
def test_settings_pickle_and_name_their_arguments(settings: Any) -> None:
    again = pickle.loads(pickle.dumps(settings))
    assert again == settings and again.arguments() == settings.arguments()
    assert type(settings)(**settings.arguments()) == settings
    assert repr(settings).startswith(type(settings).__name__ + "(")


def test_settings_refuse_what_cannot_run() -> None:
    from scaffolding import InvalidConfigError, InvalidStateError, UnknownNameError

    with pytest.raises(InvalidConfigError, match="unknown argument 'mi_cells'"):
        _native.Table9Config(mi_cells=[3])
    with pytest.raises(UnknownNameError):
        _native.Table9Config(frames=["polar"])
    with pytest.raises(InvalidConfigError, match="must be a list"):
        _native.Table10Config(metrics="cos")
    with pytest.raises(InvalidConfigError, match="steps"):
        _native.Table10Config(steps=1, eval_points=2)
    with pytest.raises(InvalidConfigError, match="at least one trial"):
        _native.TuneConfig(trials=0)
    with pytest.raises(InvalidStateError, match="state of a Table9Config"):
        _native.Table9Config._from_json("{}")
