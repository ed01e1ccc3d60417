"""The example law of ``formation-mj new``: displacement consensus of the controlled points, pinned
to a leader where one is given (``formation-mj new`` copies this folder into a package of one's own)."""
