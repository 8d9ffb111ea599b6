"""Aerodynamic tables and coefficient build-up."""
