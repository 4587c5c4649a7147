"""Every public name is documented, in the module and in the type stubs."""

import ast
import inspect
import pathlib
import pydoc

import graspforce as gf

STUBS = pathlib.Path(gf.__file__).with_name("__init__.pyi")


def public_members(cls):
    return [n for n in dir(cls) if not n.startswith("_")]


def test_every_public_name_has_a_docstring():
    assert gf.__doc__ and "prepare" in gf.__doc__
    for name in gf.__all__:
        obj = getattr(gf, name)
        if isinstance(obj, tuple):
            continue
        assert inspect.getdoc(obj), name
        if inspect.isclass(obj):
            for member in public_members(obj):
                assert inspect.getdoc(getattr(obj, member)), f"{name}.{member}"


def test_help_names_the_arguments():
    text = pydoc.render_doc(gf.prepare, renderer=pydoc.plaintext)
    for word in ("magnitude", "method", "tolerance", "hierarchy", "settings"):
        assert word in text, word
    text = pydoc.render_doc(gf.Solver, renderer=pydoc.plaintext)
    assert "solve_many" in text and "warm" in text and "GIL" in text


def test_stubs_cover_every_public_name():
    tree = ast.parse(STUBS.read_text())
    top = {}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef)):
            top[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            top[node.target.id] = node
    for name in gf.__all__:
        assert name in top, name
        obj = getattr(gf, name)
        if inspect.isclass(obj):
            stubbed = {
                n.name if isinstance(n, ast.FunctionDef) else n.target.id
                for n in top[name].body
                if isinstance(n, (ast.FunctionDef, ast.AnnAssign))
            }
            missing = set(public_members(obj)) - stubbed
            assert not missing, (name, missing)


def test_module_doctest():
    import doctest

    failures, tried = doctest.testmod(gf, verbose=False)
    assert tried > 0 and failures == 0
