"""Procedural textured objects for the embedded default dataset."""
