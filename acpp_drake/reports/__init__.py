"""What the shipped experiment programs write besides their data: figures and ``REPORT.md``, one module per
program, kept out of the library's core.

The two papers' reproductions are :mod:`acpp_drake.reports.acpp_paper` (Fonseca, Adorno & Fraisse: Fig 1-6 and
their claims checked one by one) and :mod:`acpp_drake.reports.aosc_paper` (Tee & Yan); the programs beyond the
papers have theirs (:mod:`~acpp_drake.reports.payload`, :mod:`~acpp_drake.reports.task_space`,
:mod:`~acpp_drake.reports.lcm_loop`). Figures are drawn headless (Agg).
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

__all__ = ["save_figure"]


def save_figure(figure, path: Path, dpi: int = 110) -> Path:
    """Lays ``figure`` out tightly, writes it at ``dpi`` and closes it.

    Args:
        figure: a Matplotlib figure.
        path: the image file to write (its suffix picks the format).
        dpi: the resolution [dots per inch] (the task-space figures keep their 120).

    Returns:
        ``path``.
    """
    figure.tight_layout()
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    return path
