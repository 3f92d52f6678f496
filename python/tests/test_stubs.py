"""The type stubs (breakage/_native.pyi) are the native module's: every public name, every
method and property of its classes, and each callable's parameters as PyO3 reports them."""

import ast
import inspect
import pathlib

import breakage
from breakage import _native

STUB = pathlib.Path(breakage.__file__).with_name("_native.pyi")


def stub_tree():
    tree = ast.parse(STUB.read_text())
    funcs = {n.name: n for n in tree.body if isinstance(n, ast.FunctionDef)}
    classes = {
        n.name: {m.name: m for m in n.body if isinstance(m, ast.FunctionDef)}
        for n in tree.body
        if isinstance(n, ast.ClassDef)
    }
    return funcs, classes


def params(node):
    a = node.args
    names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
    return [n for n in names if n != "self"]


def runtime_params(obj):
    try:
        sig = inspect.signature(obj)
    except (TypeError, ValueError):
        return None
    return [p for p in sig.parameters if p not in ("self", "$self", "cls", "$cls")]


def test_the_package_ships_its_stubs_and_marker():
    assert STUB.exists()
    assert STUB.with_name("py.typed").exists()


def test_every_native_name_has_its_stub_with_its_parameters():
    funcs, classes = stub_tree()
    public = [n for n in dir(_native) if not n.startswith("_")]
    for name in public:
        obj = getattr(_native, name)
        if inspect.isclass(obj):
            assert name in classes, f"class {name} has no stub"
            members = classes[name]
            for m in (m for m in dir(obj) if not m.startswith("_")):
                assert m in members, f"{name}.{m} has no stub"
                got = runtime_params(getattr(obj, m))
                if got is not None and not isinstance(inspect.getattr_static(obj, m), property):
                    assert got == params(members[m]), (name, m, got, params(members[m]))
            init = runtime_params(obj)
            if init is not None:
                assert init == params(members["__init__"]), (name, init)
        elif callable(obj):
            assert name in funcs, f"function {name} has no stub"
            got = runtime_params(obj)
            if got is not None:
                assert got == params(funcs[name]), (name, got)


def test_every_public_name_has_a_docstring():
    for name in breakage.__all__:
        obj = getattr(breakage, name)
        if callable(obj):
            assert (obj.__doc__ or "").strip(), f"{name} has no docstring"
