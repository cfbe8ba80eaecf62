"""Registered scenarios; see registry.py."""
