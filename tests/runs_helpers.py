"""Run specs for the executor tests; a module of its own so that worker processes can import them."""

import os
from dataclasses import dataclass
from pathlib import Path

from acpp_drake.studies.specs import JointSpaceRun


@dataclass(frozen=True)
class DiesOnce:
    """Kills its worker process the first time it runs (``flag`` absent), then runs ``run``."""

    name: str
    run: JointSpaceRun
    flag: str

    def execute(self):
        if not Path(self.flag).exists():
            Path(self.flag).write_text("died once")
            os._exit(1)
        return self.run.execute()

    def describe(self, logs) -> str:
        return self.run.describe(logs)


def reduce_with_generator(scale, logs):
    """A reducer whose code holds a nested code object (the generator expression)."""
    return {"total": sum(scale * value for value in logs["q"].ravel())}
