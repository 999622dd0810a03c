"""pymdptoolbox's interface on apsolve: ``from apsolve import mdptoolbox`` instead of
``import mdptoolbox``. ``mdp`` has its eight solver classes, each with an optional
``persistence=``; ``example`` its forest, rand and small problems; ``util`` its checks,
raising the exceptions of ``error``. Differences: docs/python.md, "pymdptoolbox scripts".
"""
from . import error, example, mdp, util

__all__ = ["error", "example", "mdp", "util"]
