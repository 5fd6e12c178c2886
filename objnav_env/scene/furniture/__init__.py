"""Procedural furniture meshes, one builder per category and variant (``catalog``)."""
