"""Built-in component types (registered by :mod:`reachflow.builtin`)."""
