"""Scene files: the JSON schema, mesh manifests, validation machinery and whole-scene checks."""
