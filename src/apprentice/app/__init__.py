"""Composition roots and command-line front ends (they import the parts; no part imports them)."""
