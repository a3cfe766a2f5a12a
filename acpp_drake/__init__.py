"""Adaptive manipulator control on Drake's systems framework: the ACPP controller of Fonseca, Adorno and
Fraisse, its baselines, and the adaptive operational-space controller of Tee and Yan.

Docstrings cite the papers' errata by label (``ERRATA A1`` ... ``B8``): each is explained, with the code
that handles it and the test that shows it, in ``docs/ERRATA.md`` of the project.
"""

__version__ = "0.2.0.dev0"
