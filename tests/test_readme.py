"""The README's promises: its example runs and prints what the text says, its URDF snippet means what the
text says, and CI runs its test command."""

import re
from pathlib import Path

import numpy as np
import pytest

from acpp_drake import arms

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_quick_start_has_two_commands_and_ci_runs_the_second():
    quick_start = README.split("## Quick start", 1)[1]
    block = re.search(r"```bash\n(.*?)```", quick_start, re.S).group(1).strip().splitlines()
    assert len(block) == 2
    assert block[1] in (ROOT / ".ci" / "run").read_text()


def test_example_composes_acpp_into_a_diagram(capsys):
    example = re.search(r"## Use it in your own diagram\n\n```python\n(.*?)```", README, re.S).group(1)
    assert len(example.splitlines()) <= 21
    exec(compile(example, "README example", "exec"), {})
    estimate = np.array(capsys.readouterr().out.strip(" []\n").split(), dtype=float)
    assert estimate.shape == (7,) and np.all(estimate >= 0.015)
    # The text quotes the estimate and how far below the truth it is.
    quoted = re.search(r"it\nreads `\[([0-9. ]+)\]` kg m², ([0-9]+) to ([0-9]+) times below", README)
    np.testing.assert_allclose(estimate, np.array(quoted.group(1).split(), dtype=float), atol=5e-4)
    ratio = arms.true_reflected_inertia("lbr4p") / estimate
    assert (round(ratio.min()), round(ratio.max())) == (int(quoted.group(2)), int(quoted.group(3)))


ARM = """<?xml version="1.0"?>
<robot name="one_joint" xmlns:drake="http://drake.mit.edu">
  <link name="base"/>
  <link name="link_1"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="weld" type="fixed"><parent link="world"/><child link="base"/></joint>
  <joint name="joint_1" type="revolute"><parent link="base"/><child link="link_1"/><axis xyz="0 0 1"/>
    <limit effort="10" velocity="2" lower="-3" upper="3"/>{under_joint}</joint>
  {transmission}
</robot>
"""


@pytest.mark.parametrize("placement", ["transmission", "under_joint"])
def test_the_urdf_snippet_counts_inside_the_transmission_only(tmp_path, placement):
    snippet = re.search(r"## Your own arm\n.*?```xml\n(.*?)```", README, re.S).group(1)
    tags = "\n".join(line for line in snippet.splitlines() if "drake:" in line)
    path = tmp_path / "arm.urdf"
    if placement == "transmission":
        path.write_text(ARM.format(under_joint="", transmission=snippet))
        expected = 7.17e-5 * 160**2  # the snippet's comment: 1.84 kg m^2
    else:
        bare = re.sub(
            r"<actuator name=\"joint_1_motor\">.*?</actuator>", '<actuator name="joint_1_motor"/>', snippet, flags=re.S
        )
        path.write_text(ARM.format(under_joint=tags, transmission=bare))
        expected = 0.0  # silently ignored
    assert arms.true_reflected_inertia(path) == pytest.approx([expected], rel=1e-12, abs=0.0)


def test_every_cited_erratum_is_explained_in_the_shipped_errata():
    """Docstrings cite ``ERRATA A1`` ... ; docs/ERRATA.md (in the project, not outside it) explains each."""
    errata = (ROOT / "docs" / "ERRATA.md").read_text()
    explained = set(re.findall(r"^## ([AB][0-9]+) — ", errata, re.M))
    cited = set()
    for path in [*ROOT.glob("acpp_drake/**/*.py"), *ROOT.glob("experiments/*.py"), ROOT / "README.md"]:
        for group in re.findall(r"ERRATA((?:,? ?(?:and )?[AB][0-9]+(?:-[AB]?[0-9]+)?)+)", path.read_text()):
            cited.update(re.findall(r"[AB][0-9]+", group))
    assert {"A1", "A9", "B1", "B8"} <= explained
    assert cited and cited <= explained, sorted(cited - explained)


def test_nothing_links_outside_the_project():
    """README, docs and docstrings never point into the developers' reference folder."""
    for path in [
        ROOT / "README.md",
        *ROOT.glob("docs/**/*.md"),
        *ROOT.glob("acpp_drake/**/*.py"),
        *ROOT.glob("examples/*.py"),
    ]:
        assert "../shared" not in path.read_text(), path


def test_version_is_the_package_metadata_and_the_changelog_has_it():
    import importlib.metadata

    import acpp_drake

    assert importlib.metadata.version("acpp_drake") == acpp_drake.__version__
    changelog = (ROOT / "CHANGELOG.md").read_text()
    assert "## [Unreleased]" in changelog and re.search(r"^## \[0\.1\.0\] - \d{4}-\d{2}-\d{2}$", changelog, re.M)


def test_the_load_arm_snippet_runs_on_example_robot_data():
    """As written: it finds the descriptions through the package's metadata, wherever pip put them."""
    import warnings

    try:
        arms.example_robot_data_folder()
    except ValueError:
        pytest.skip("example-robot-data is a test dependency")
    snippet = re.search(r"becomes an arm in one call.*?```python\n(.*?)```", README, re.S).group(1)
    assert "share/example-robot-data" not in snippet
    namespace = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the Panda's mimic finger constraint is dropped, with a notice
        exec(compile(snippet, "README load_arm", "exec"), namespace)
    plant = namespace["plant"]
    assert plant.num_positions() == plant.num_actuators() == 7  # as the snippet's comment says
    np.testing.assert_allclose(arms.true_reflected_inertia(namespace["panda"]), 0.4)


def test_the_fast_path_and_the_progress_bars_are_core_dependencies():
    """pip install . must give the compiled backend and the studies' progress bars (not an extra)."""
    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    names = {re.split(r"[<>=\[ ]", requirement)[0] for requirement in project["dependencies"]}
    assert {"drake", "numba", "tqdm"} <= names and "fast" not in project["optional-dependencies"]
