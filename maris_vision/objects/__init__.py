"""Object models: the model type and its loaders (model), the generated library (library)."""
