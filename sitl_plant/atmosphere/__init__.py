"""Atmosphere models."""
