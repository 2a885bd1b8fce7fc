"""model/ has one public kernel surface (issue 22): no skyloc module reaches into a private name of
a model/ module it is not, and the forwarded kernels of skyloc.model.kernels are the live ones.

Checked with ast over every module: ``from skyloc.model.x import _name`` (module-level or
function-local, absolute or relative) and ``x._name`` where ``x`` is a name bound to a model
module (``from ..model import ranging`` / ``import skyloc.model.ranging as x``).
"""

import ast
import pathlib

import numpy as np
import pytest
from package_tree import write_package

SRC = pathlib.Path(__file__).resolve().parents[1] / "src" / "skyloc"


def _module_of(path: pathlib.Path, root: pathlib.Path) -> tuple[str, str]:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
        return ".".join(parts), ".".join(parts)
    return ".".join(parts), ".".join(parts[:-1])


def _absolute(mod: str | None, level: int, package: str) -> str:
    if not level:
        return mod or ""
    base = package.split(".")
    base = base[: len(base) - level + 1]
    return ".".join(base + ([mod] if mod else []))


def _private(name: str) -> bool:
    return name.startswith("_") and not (name.startswith("__") and name.endswith("__"))


def private_model_reaches(root: pathlib.Path) -> list[str]:
    """``file:line name`` for every private name of a model/ module used outside that module."""
    found = []
    for f in sorted(root.rglob("*.py")):
        module, package = _module_of(f, root)
        tree = ast.parse(f.read_text(), str(f))
        model_names: dict[str, str] = {}   # local name -> the model module it is bound to
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom):
                src = _absolute(node.module, node.level, package)
                for a in node.names:
                    full = f"{src}.{a.name}"
                    if src.startswith("skyloc.model") and _private(a.name) and src != module:
                        found.append(f"{f.relative_to(root.parent)}:{node.lineno} {src}.{a.name}")
                    if full.startswith("skyloc.model.") and (root.parent / (full.replace(".", "/") + ".py")).exists():
                        model_names[a.asname or a.name] = full
            elif isinstance(node, ast.Import):
                for a in node.names:
                    if a.name.startswith("skyloc.model.") and a.asname:
                        model_names[a.asname] = a.name
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name)
                    and model_names.get(node.value.id, module) != module):
                found.append(f"{f.relative_to(root.parent)}:{node.lineno} {model_names[node.value.id]}.{node.attr}")
    return found


def test_no_module_reaches_into_a_private_name_of_model():
    found = private_model_reaches(SRC)
    assert not found, ("private names of model/ used from another module (make them public in "
                       "skyloc.model.kernels or their module):\n" + "\n".join(found))


def test_the_checker_sees_each_kind_of_reach(tmp_path):
    pkg = write_package(tmp_path, {
        "model/ranging.py": "_pair = 1\ndef f():\n    return _pair\n",
        "mission/x.py": ("from ..model import ranging\n"
                         "from ..model.ranging import _pair\n"
                         "import skyloc.model.ranging as rg\n"
                         "def f():\n    from skyloc.model.ranging import _mix\n"
                         "    return ranging._C_WP, rg._KERNELS, ranging.__name__\n"),
    })
    found = sorted(s.split(" ", 1)[1] for s in private_model_reaches(pkg))
    assert found == ["skyloc.model.ranging._C_WP", "skyloc.model.ranging._KERNELS", "skyloc.model.ranging._mix",
                     "skyloc.model.ranging._pair"]


def test_kernels_forwards_the_live_bindings():
    """After ensure_compiled, the forwarded names are the compiled dispatchers of their modules."""
    pytest.importorskip("numba")
    from skyloc.model import kernels, ranging, trilateration

    kernels.ensure_compiled()
    assert kernels.solve_node is trilateration.solve_node
    assert kernels.pair_measurement is ranging.pair_measurement
    assert hasattr(kernels.pair_measurement, "py_func")   # a numba dispatcher, callable from a kernel
    assert set(kernels.__all__) <= set(dir(kernels))
    with pytest.raises(AttributeError):
        kernels._pair  # noqa: B018


def test_the_public_pair_kernel_is_the_keyed_measurement():
    """pair_key + pair_measurement give measure_keyed_at's numbers (the formula's one home)."""
    from skyloc import Drone, Radio
    from skyloc.model import kernels, ranging

    drone, radio, key = Drone(15, gamma_d=1.0, gamma_h=0.5), Radio(60, 0.3), 7
    W = np.array([[0.0, 0.0], [20.0, 5.0]])
    P = np.array([[10.0, 30.0], [40.0, -3.0], [5.0, 2.0]])
    wi, ni = np.meshgrid(np.arange(2), np.arange(3), indexing="ij")
    m = ranging.measure_keyed_at(W, P, wi.ravel(), ni.ravel(), drone, radio, key)
    kh = ranging.key_hash(key)
    for t, (w, j) in enumerate(zip(wi.ravel(), ni.ravel())):
        # from Python a dispatcher returns a uint64 as an int: give it back its type
        base = np.uint64(kernels.pair_key(kh, np.uint64(w), np.uint64(kernels.node_hash(np.uint64(j)))))
        s, g, below, ok = kernels.pair_measurement(W[w, 0], W[w, 1], P[j, 0], P[j, 1], base, drone.gamma_d,
                                                   drone.gamma_h, drone.h, radio.eps_s, radio.r)
        assert (s, g, below, ok) == (m.slant[t], m.ground[t], m.below[t], m.in_range[t])
