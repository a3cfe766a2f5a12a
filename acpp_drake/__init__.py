"""Adaptive manipulator control on Drake's systems framework: the ACPP controller of Fonseca, Adorno and
Fraisse, its baselines, and the adaptive operational-space controller of Tee and Yan."""
