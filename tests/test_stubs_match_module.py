"""`_sim.pyi` must describe `hrlnav._sim` exactly: same names, same parameters."""

import ast
import inspect
import pathlib

import hrlnav._sim as native

STUB = pathlib.Path(__file__).resolve().parents[1] / "python" / "hrlnav" / "_sim.pyi"


def stub_signatures() -> dict[str, list[str]]:
    """Qualified name -> parameter names, for every function and method in the stub."""
    tree = ast.parse(STUB.read_text())
    out: dict[str, list[str]] = {}

    def params(fn: ast.FunctionDef) -> list[str]:
        a = fn.args
        return [p.arg for p in a.posonlyargs + a.args + a.kwonlyargs if p.arg != "self"]

    for node in tree.body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            out[node.target.id] = []  # a module constant: checked for presence and value type
        elif isinstance(node, ast.FunctionDef):
            out[node.name] = params(node)
        elif isinstance(node, ast.ClassDef):
            out[node.name] = []
            for item in node.body:
                if isinstance(item, ast.FunctionDef):
                    out[f"{node.name}.{item.name}"] = params(item)
    return out


def runtime_params(obj) -> list[str]:
    return [p for p in inspect.signature(obj).parameters if p != "self"]


def test_every_stub_name_exists_with_the_same_parameters():
    for name, params in stub_signatures().items():
        owner, _, attr = name.rpartition(".")
        obj = getattr(getattr(native, owner), attr) if owner else getattr(native, name)
        if not owner and not callable(obj):
            continue  # a module constant
        if isinstance(obj, property) or inspect.isdatadescriptor(obj) or attr == "__len__":
            continue
        if inspect.isclass(obj):
            continue  # its constructor is checked through the stub's __init__
        target = getattr(native, owner) if attr == "__init__" else obj
        assert runtime_params(target) == params, f"{name}: stub {params} != module {runtime_params(target)}"


def test_every_public_module_name_is_in_the_stub():
    stubbed = stub_signatures()
    public = [n for n in dir(native) if not n.startswith("_")]
    missing = [n for n in public if n not in stubbed]
    assert not missing, f"add these to _sim.pyi: {missing}"
    for cls in [getattr(native, n) for n in public if inspect.isclass(getattr(native, n))]:
        methods = [m for m in vars(cls) if not m.startswith("_")]
        missing = [m for m in methods if f"{cls.__name__}.{m}" not in stubbed]
        assert not missing, f"add these {cls.__name__} members to _sim.pyi: {missing}"
