"""The README's promises: its example runs, and CI runs its test command."""

import re
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def test_quick_start_has_two_commands_and_ci_runs_the_second():
    quick_start = README.split("## Quick start", 1)[1]
    block = re.search(r"```bash\n(.*?)```", quick_start, re.S).group(1).strip().splitlines()
    assert len(block) == 2
    assert block[1] in (ROOT / ".ci" / "run").read_text()


def test_example_composes_acpp_into_a_diagram(capsys):
    example = re.search(r"## Use it in your own diagram\n\n```python\n(.*?)```", README, re.S).group(1)
    assert len(example.splitlines()) <= 20
    exec(compile(example, "README example", "exec"), {})
    estimate = np.array(capsys.readouterr().out.strip(" []\n").split(), dtype=float)
    assert estimate.shape == (7,) and np.all(estimate >= 0.015)
