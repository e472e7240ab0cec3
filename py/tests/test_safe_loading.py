"""No file a user is handed runs code when it is read: the package's source holds no call that
unpickles or evaluates what it reads, outside an allow-list that says why."""

from __future__ import annotations

import ast
from pathlib import Path

import scaffolding

PACKAGE = Path(scaffolding.__file__).parent

#: ``(file relative to the package, call)`` pairs that are allowed, each with its reason.
ALLOWED: dict[tuple[str, str], str] = {}


#: Calls that unpickle, or evaluate a string as code, whatever their arguments.
UNSAFE = {
    f"{module}.{function}"
    for module in ("pickle", "cPickle", "marshal", "dill", "cloudpickle")
    for function in ("load", "loads", "Unpickler")
} | {"eval", "exec", "builtins.eval", "builtins.exec", "yaml.load"}


def _keyword(call: ast.Call, name: str) -> object:
    """The constant value of the keyword argument ``name`` of ``call``: ``None`` when it is
    absent, ``...`` when it is not a constant."""
    for k in call.keywords:
        if k.arg == name:
            return k.value.value if isinstance(k.value, ast.Constant) else ...
    return None


def unsafe_calls(tree: ast.AST) -> list[tuple[int, str]]:
    """``(line, call)`` for each call in ``tree`` that can run code from the data it reads:
    those of :data:`UNSAFE`, ``torch.load`` without ``weights_only=True`` and
    ``numpy.load`` with an ``allow_pickle`` other than ``False``."""
    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        name = ast.unparse(node.func)
        if (
            name in UNSAFE
            or (name == "torch.load" and _keyword(node, "weights_only") is not True)
            or (
                name in {"np.load", "numpy.load"}
                and _keyword(node, "allow_pickle") not in (None, False)
            )
        ):
            found.append((node.lineno, name))
    return found


def test_the_detector_finds_each_unsafe_call() -> None:
    source = """
import pickle, torch, numpy as np
pickle.loads(b"")
pickle.load(f)
torch.load(f)
torch.load(f, weights_only=False)
np.load(f, allow_pickle=True)
eval("1")
exec("x = 1")
torch.load(f, weights_only=True)
np.load(f)
np.load(f, allow_pickle=False)
json.loads("1")
"""
    assert [name for _, name in unsafe_calls(ast.parse(source))] == [
        "pickle.loads",
        "pickle.load",
        "torch.load",
        "torch.load",
        "np.load",
        "eval",
        "exec",
    ]


def test_no_reader_in_the_package_unpickles_or_evaluates_what_it_reads() -> None:
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 20, PACKAGE
    found = [
        f"{path.relative_to(PACKAGE)}:{line}: {name}"
        for path in files
        for line, name in unsafe_calls(ast.parse(path.read_text(encoding="utf-8")))
        if (str(path.relative_to(PACKAGE)), name) not in ALLOWED
    ]
    assert not found, "calls that can run code from what they read:\n" + "\n".join(found)
