"""Trim solver."""
