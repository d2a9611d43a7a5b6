"""Tables (rich) and figures (matplotlib)."""
