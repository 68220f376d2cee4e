"""The .pyi stubs name exactly what the extension exports, member by member."""

import ast
import pathlib

from fmaac import _fmaac

STUB = pathlib.Path(__file__).resolve().parents[1] / "fmaac" / "_fmaac.pyi"


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_the_stubs_match_the_extension():
    tree = ast.parse(STUB.read_text())
    stubbed = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            stubbed[node.name] = public(
                n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            )
        elif isinstance(node, ast.FunctionDef):
            stubbed[node.name] = None
        elif isinstance(node, ast.AnnAssign):
            stubbed[node.target.id] = None
    exported = public(dir(_fmaac)) - {"fmaac"}
    assert set(stubbed) == exported
    for name, members in stubbed.items():
        obj = getattr(_fmaac, name)
        if members is not None and not issubclass(obj, BaseException):
            assert members == public(dir(obj)), name
