"""Effective permeability of cell networks and discrete-vs-continuum validity studies."""
