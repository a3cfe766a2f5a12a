"""The package's public face: every module lists its public names in ``__all__`` and each is importable; the
package and each area export their entry points; no module imports another's private name or reaches into
another object's private attributes; no module of the package is over 600 lines."""

import ast
import importlib
import pkgutil
from pathlib import Path

import pytest

import acpp_drake

PACKAGE = Path(acpp_drake.__file__).resolve().parent
MODULES = sorted(
    name for _, name, _ in pkgutil.walk_packages([str(PACKAGE)], prefix="acpp_drake.") if "._models" not in name
)


@pytest.mark.parametrize("name", ["acpp_drake", *MODULES])
def test_every_module_lists_importable_public_names(name):
    module = importlib.import_module(name)
    assert hasattr(module, "__all__"), f"{name} has no __all__"
    missing = [entry for entry in module.__all__ if not hasattr(module, entry)]
    assert not missing, f"{name}.__all__ lists names it does not have: {missing}"
    assert len(set(module.__all__)) == len(module.__all__), f"{name}.__all__ lists a name twice"
    private = [entry for entry in module.__all__ if entry.startswith("_") and entry != "__version__"]
    assert not private, f"{name}.__all__ lists private names: {private}"


def test_the_package_exports_its_entry_points():
    for entry in (
        "load_arm",
        "make_true_plant",
        "make_control_plant",
        "AdaptiveActuatorInertiaController",
        "InertialParameterAdaptiveController",
        "build_joint_space_loop",
        "simulate",
        "rule_gains",
        "JointSpaceRun",
        "execute_all",
        "recommend",
        "compile_controller",
    ):
        assert entry in acpp_drake.__all__ and callable(getattr(acpp_drake, entry)), entry
    # Each area exports every public name of its modules (one import line per area in user code).
    for area in ("arms", "adaptation", "analysis", "hardware", "studies"):
        package = importlib.import_module(f"acpp_drake.{area}")
        for module_name in [name for name in MODULES if name.startswith(f"acpp_drake.{area}.")]:
            module = importlib.import_module(module_name)
            absent = sorted(set(module.__all__) - set(package.__all__))
            assert not absent, f"acpp_drake.{area} does not export {module_name}'s {absent}"


def files():
    return sorted(path for path in PACKAGE.rglob("*.py") if "_models" not in path.parts)


def test_no_module_imports_a_private_name_of_another():
    crossings = []
    for path in files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("acpp_drake"):
                crossings += [
                    f"{path.name}: {node.module}.{a.name}"
                    for a in node.names
                    if a.name.startswith("_") and not a.name.startswith("__")
                ]
    assert crossings == []


def test_no_module_reads_private_attributes_of_another_object():
    """``x._name`` only on ``self``/``cls``: what a module needs of another object is public."""
    reads = []
    for path in files():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__"):
                if not (isinstance(node.value, ast.Name) and node.value.id in ("self", "cls")):
                    reads.append(f"{path.relative_to(PACKAGE)}:{node.lineno} {ast.unparse(node)}")
    assert reads == []


def test_no_module_is_over_600_lines():
    long = {str(path.relative_to(PACKAGE)): n for path in files() if (n := len(path.read_text().splitlines())) > 600}
    assert long == {}
