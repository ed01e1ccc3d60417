"""A sweep's chunk function for worker processes that know the toy paper (the registry of a spawned
worker lists the shipped papers only)."""

import dataclasses

from formation_mj import sweep
from formation_mj.registry import PAPERS

from .kind import KIND

_chunk = sweep._chunk  # the real one, taken before a test puts ``chunk`` in its place


def chunk(jobs):
    """``sweep._chunk`` with the toy paper registered, batched (as the parent's test has it)."""
    if KIND.name not in PAPERS:
        PAPERS.register(dataclasses.replace(KIND, batched=True))
    return _chunk(jobs)
