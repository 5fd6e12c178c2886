"""Walkable space: the navigation grid, free-space rasters and goal view points."""
