"""The exact CDT checker (cdt_checker) and the hypothesis input strategies (strategies), shared test helpers."""
