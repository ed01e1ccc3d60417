"""One folder per paper: its ``[law]`` model, law, metrics, figures, rerun entities and PaperKind.

Kept empty, so that importing a paper's ``law`` imports nothing else (see ``registry.py``).
"""
