"""Fitting the simulator's motion templates from real OpenSim inverse kinematics.

A development tool, not needed to simulate: ``python -m analysis.simulate.fitting`` (``make
templates``) reads ``../shared/datasets/kinematics`` and rewrites the committed coefficients
and their provenance in ``analysis/simulate/templates/``.
"""

from analysis.simulate.fitting.fit_templates import fit_all, main, write_templates

__all__ = ["fit_all", "main", "write_templates"]
