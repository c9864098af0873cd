"""The world: the scene model, TOML scene files, the built-in scenes, and the checks made before any work."""
