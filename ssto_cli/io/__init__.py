"""Case files, vehicle files and result files: the package edges (pydantic, YAML, HDF5)."""
