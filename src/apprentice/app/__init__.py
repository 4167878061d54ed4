"""Composition roots and command-line interfaces: where the units are put together."""
