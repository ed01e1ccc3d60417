"""formation-mj: published multi-robot formation laws run on MuJoCo, checked against their papers."""

__version__ = "0.1.0"
