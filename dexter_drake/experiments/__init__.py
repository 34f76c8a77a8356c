"""The paper's experiments as functions returning plain data (dicts and dataclasses)."""
