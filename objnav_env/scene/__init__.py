"""Scenes: specification, JSON files, procedural generation, meshes, navigation."""
