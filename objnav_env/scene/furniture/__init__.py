"""Procedural furniture meshes (trimesh), one builder per category and variant (``catalog``)."""
