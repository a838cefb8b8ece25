"""Object models: the model type and its loaders (model), the mesh-building helpers (meshing), the
generated library (library) and the seeded procedural families (procedural)."""
