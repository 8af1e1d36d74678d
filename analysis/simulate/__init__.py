"""Simulation of body-worn IMUs: rigid-body sensor model now, the cohort later."""
