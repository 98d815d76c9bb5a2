"""Scenario files: safe bounded YAML with locations, expressions of time, and the loader that
merges ``extends``, applies ``--set`` overrides and parses a checked description."""
