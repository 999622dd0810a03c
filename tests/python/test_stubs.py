"""The type stubs python/apsolve/_apsolve.pyi against the built extension: the same names, and
for every function and method the same parameters, in order, with a default exactly where
the binding has one (read from pybind11's signature line)."""
import ast
import pathlib

import apsolve._apsolve as ext
from conftest import SOURCE

STUB = SOURCE / "python" / "apsolve" / "_apsolve.pyi"


def binding_parameters(obj):
    """[(name, has_default)] from pybind11's first docstring line "f(a: T, b: T = x) -> R"."""
    line = obj.__doc__.splitlines()[0]
    inner = line[line.index("(") + 1:line.rindex(") ->")]
    params, depth, current = [], 0, ""
    for ch in inner + ",":
        if ch in "([{":
            depth += 1
        elif ch in ")]}":
            depth -= 1
        if ch == "," and depth == 0:
            if current.strip():
                name = current.split(":")[0].strip()
                params.append((name, "=" in current))
            current = ""
        else:
            current += ch
    return [p for p in params if p[0] != "self"]


def stub_parameters(node):
    args = node.args.args
    defaults = [False] * (len(args) - len(node.args.defaults)) + [True] * len(node.args.defaults)
    return [(a.arg, d) for a, d in zip(args, defaults) if a.arg != "self"]


def stub_tree():
    return ast.parse(STUB.read_text())


def test_module_names_match():
    tree = stub_tree()
    stubbed = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            stubbed.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            stubbed.add(node.target.id)
    public = {n for n in dir(ext) if not n.startswith("__") or n == "__version__"}
    assert stubbed == public


def test_function_parameters_match():
    for node in stub_tree().body:
        if isinstance(node, ast.FunctionDef):
            assert stub_parameters(node) == binding_parameters(getattr(ext, node.name)), node.name


def test_model_members_match():
    cls = next(n for n in stub_tree().body if isinstance(n, ast.ClassDef) and n.name == "Model")
    members = {}
    for node in cls.body:
        if isinstance(node, ast.FunctionDef):
            members[node.name] = node
    bound = {k for k, v in vars(ext.Model).items()
             if not k.startswith("__") or k in ("__getstate__", "__setstate__")}
    bound.discard("__init__")
    assert set(members) == bound
    for name, node in members.items():
        attr = vars(ext.Model)[name]
        if isinstance(attr, property):
            assert any(isinstance(d, ast.Name) and d.id == "property"
                       for d in node.decorator_list), name
        else:
            assert stub_parameters(node) == binding_parameters(attr), name


def test_package_is_typed():
    assert (SOURCE / "python" / "apsolve" / "py.typed").exists()
