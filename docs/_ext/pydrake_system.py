"""The ``.. pydrake_system::`` directive of Drake's documentation, which is not in the drake wheel: it draws a
system's input ports on the left of its name and its output ports on the right, as Drake's own
(``doc/doxygen_cxx/system_doxygen.py``) does, from the same YAML body (``name``, ``input_ports``,
``output_ports``)."""

from __future__ import annotations

import html

import yaml
from docutils import nodes
from docutils.parsers.rst import Directive


def system_table(name: str, inputs: list[str], outputs: list[str]) -> str:
    """The HTML table of a system: one row per port, inputs with an arrow in on the left, outputs on the right."""
    rows = max(len(inputs), len(outputs), 1)
    cells = []
    for i in range(rows):
        left = (
            f"<td class='pydrake-port pydrake-input'>{html.escape(inputs[i])} &rarr;</td>"
            if i < len(inputs)
            else "<td></td>"
        )
        right = (
            f"<td class='pydrake-port pydrake-output'>&rarr; {html.escape(outputs[i])}</td>"
            if i < len(outputs)
            else "<td></td>"
        )
        middle = f"<td class='pydrake-system-name' rowspan='{rows}'>{html.escape(name)}</td>" if i == 0 else ""
        cells.append(f"<tr>{left}{middle}{right}</tr>")
    return "<table class='pydrake-system'>" + "".join(cells) + "</table>"


class PydrakeSystem(Directive):
    has_content = True

    def run(self):
        try:
            spec = yaml.safe_load("\n".join(self.content)) or {}
        except yaml.YAMLError as error:
            raise self.error(f"pydrake_system: the body is not YAML: {error}") from None
        if not isinstance(spec, dict) or "name" not in spec:
            raise self.error("pydrake_system: the body needs a 'name'")
        unknown = set(spec) - {"name", "input_ports", "output_ports"}
        if unknown:
            raise self.error(f"pydrake_system: unknown keys {sorted(unknown)}")
        inputs, outputs = (
            [str(p) for p in spec.get("input_ports") or []],
            [str(p) for p in spec.get("output_ports") or []],
        )
        text = f"{spec['name']}: inputs {', '.join(inputs) or 'none'}; outputs {', '.join(outputs) or 'none'}"
        return [
            nodes.raw("", system_table(str(spec["name"]), inputs, outputs), format="html"),
            nodes.raw("", text, format="latex"),
        ]


def setup(app):
    app.add_directive("pydrake_system", PydrakeSystem)
    app.add_css_file("pydrake_system.css")
    return {"version": "1.0", "parallel_read_safe": True, "parallel_write_safe": True}
