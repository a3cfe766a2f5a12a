"""Every parameter of every public callable of the library is documented in its ``Args:`` section, and every
callable that returns something says what in ``Returns:`` (the Google style that Sphinx's napoleon renders).

Public: every object a public module (no ``_`` in its dotted name) defines or re-exports from the package,
its functions, its classes' constructors and public methods. A method that overrides one of a Drake base
class (``DoCalcTimeDerivatives``, ...) keeps Drake's documentation. A constructor's parameters may be
documented in the class docstring or in ``__init__``'s.
"""

import importlib
import inspect
import pkgutil
import re

import pytest

import acpp_drake

SECTION = re.compile(
    r"^(?P<indent>[ \t]*)(?P<name>Args|Returns|Yields|Raises|Attributes|Example|Examples|Note|Notes):[ \t]*$", re.M
)
ENTRY = re.compile(r"^(?P<names>\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)\s*(?:\([^)]*\))?\s*:(?:\s|$)")


def sections(doc: str) -> dict[str, str]:
    """The body of each Google-style section of ``doc`` (dedented docstring), by section name."""
    doc = inspect.cleandoc(doc or "")
    found = list(SECTION.finditer(doc))
    bodies = {}
    for i, match in enumerate(found):
        end = found[i + 1].start() if i + 1 < len(found) else len(doc)
        bodies[match["name"]] = doc[match.end() : end]
    return bodies


def documented_names(body: str) -> set[str]:
    """The parameter names an ``Args:`` body lists: its entries at the first indentation level."""
    lines = [line for line in body.splitlines() if line.strip()]
    if not lines:
        return set()
    indent = len(lines[0]) - len(lines[0].lstrip())
    names = set()
    for line in lines:
        if len(line) - len(line.lstrip()) != indent:
            continue
        entry = ENTRY.match(line.strip())
        if entry:
            names.update(name.strip().lstrip("*") for name in entry["names"].split(","))
    return names


def public_modules():
    for info in pkgutil.walk_packages(acpp_drake.__path__, "acpp_drake."):
        if not any(part.startswith("_") for part in info.name.split(".")):
            yield importlib.import_module(info.name)


def overrides_drake(cls, name: str) -> bool:
    return any(name in vars(base) for base in cls.__mro__[1:] if not base.__module__.startswith("acpp_drake"))


def public_callables():
    """``(qualified name, callable, docstrings where its parameters may be documented)``, each object once."""
    seen = set()
    for module in [acpp_drake, *public_modules()]:
        for name in getattr(module, "__all__", None) or [n for n in vars(module) if not n.startswith("_")]:
            obj = getattr(module, name)
            if not getattr(obj, "__module__", "").startswith("acpp_drake") or id(obj) in seen:
                continue
            if inspect.isfunction(obj):
                seen.add(id(obj))
                yield f"{obj.__module__}.{obj.__qualname__}", obj, [obj.__doc__]
            elif inspect.isclass(obj):
                seen.add(id(obj))
                init = vars(obj).get("__init__")
                if init is not None:
                    yield f"{obj.__module__}.{obj.__qualname__}", init, [obj.__doc__, init.__doc__]
                for method_name, method in vars(obj).items():
                    if method_name.startswith("_") or overrides_drake(obj, method_name):
                        continue
                    if isinstance(method, (staticmethod, classmethod)):
                        method = method.__func__
                    if inspect.isfunction(method):
                        yield f"{obj.__module__}.{obj.__qualname__}.{method_name}", method, [method.__doc__]


def parameters(function) -> list[str]:
    signature = inspect.signature(function)
    variadic = (inspect.Parameter.VAR_POSITIONAL, inspect.Parameter.VAR_KEYWORD)
    return [p.name for p in signature.parameters.values() if p.name not in ("self", "cls") and p.kind not in variadic]


def returns_something(function) -> bool:
    annotation = inspect.signature(function).return_annotation
    return (
        annotation is not inspect.Signature.empty
        and annotation not in (None, "None")
        and function.__name__ != "__init__"
    )


CALLABLES = sorted(public_callables(), key=lambda entry: entry[0])


def test_the_walk_finds_the_library():
    names = {name for name, _, _ in CALLABLES}
    assert len(CALLABLES) > 200
    assert {
        "acpp_drake.analysis.gain_rule.rule_gains",
        "acpp_drake.controllers.acpp.AdaptiveActuatorInertiaController",
    } <= names


@pytest.mark.parametrize("name, function, docs", CALLABLES, ids=[entry[0] for entry in CALLABLES])
def test_every_parameter_is_documented(name, function, docs):
    names = parameters(function)
    if not names:
        return
    listed = set().union(*(documented_names(sections(doc).get("Args", "")) for doc in docs))
    missing = [p for p in names if p not in listed]
    assert not missing, f"{name}: parameters without an Args: entry: {missing}"
    if returns_something(function):
        assert any(key in sections(doc) for doc in docs for key in ("Returns", "Yields")), (
            f"{name}: no Returns: section"
        )


def test_the_parser_reads_a_google_docstring():
    doc = """Summary.

    Args:
        first: one.
            continued: not an entry.
        second (float): two.
        third, fourth: both.

    Returns:
        a value.
    """
    assert documented_names(sections(doc)["Args"]) == {"first", "second", "third", "fourth"}
    assert set(sections(doc)) == {"Args", "Returns"}


def _drawn_inputs(cls) -> dict[str, bool]:
    """Each input port of the class docstring's ``pydrake_system`` block: is it marked ``(optional)``?"""
    block = inspect.cleandoc(cls.__doc__).split(".. pydrake_system::", 1)[1]
    ports = re.search(r"input_ports:\n((?:\s*- .*\n)+)", block + "\n")[1]
    return {
        line.strip()[2:].split(" (")[0]: line.strip().endswith("(optional)")
        for line in ports.splitlines()
        if line.strip()
    }


def _laws():
    from acpp_drake import arms
    from acpp_drake.controllers import (
        AdaptiveOperationalSpaceController,
        OperationalSpaceController,
        TaskSpaceAdaptiveController,
    )
    from acpp_drake.studies.specs import JointSpaceRun

    yield from (
        JointSpaceRun(
            name=c,
            controller=c,
            q0=(0.0,) * 3,
            q_d=(0.1,) * 3,
            model="planar3",
            duration=1.0,
            period=0.01,
            kp=9.0,
            kv=6.0,
            initial_estimate=(0.1,) * 3,
        ).make_controller()
        for c in ("pd", "idfl", "acpp", "slotine_li_natural")
    )
    planar3 = arms.make_control_plant("planar3")
    yield OperationalSpaceController(planar3, frame="planar3_tip", task_rows=(0, 1), kz=2.0, knu=4.0)
    yield AdaptiveOperationalSpaceController(
        planar3,
        frame="planar3_tip",
        task_rows=(0, 1),
        kz=2.0,
        knu=4.0,
        gamma=0.5,
        gamma_d=0.1,
        gamma_n=0.8,
        epsilon=1.6,
        initial_beta=0.01,
        initial_phi_d=0.5,
        phi_d_min=0.01,
    )
    yield TaskSpaceAdaptiveController(
        planar3,
        frame="planar3_tip",
        task_rows=(0, 1),
        task_gain=10.0,
        kd=50.0,
        period=1e-3,
        nullspace_objective="input",
    )


@pytest.mark.parametrize("law", list(_laws()), ids=lambda law: type(law).__name__ + "_" + law.get_name())
def test_the_drawn_ports_are_the_systems_and_optional_ones_say_so(law):
    """Each LeafSystem's ``pydrake_system`` block lists its input ports, those read as zero when unconnected
    marked ``(optional)`` as Drake marks them."""
    declared = {port.get_name(): default is not None for port, default in law._inputs}
    assert _drawn_inputs(type(law)) == declared
