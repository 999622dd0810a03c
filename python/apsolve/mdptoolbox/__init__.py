"""pymdptoolbox's interface on apsolve: ``from apsolve import mdptoolbox`` instead of
``import mdptoolbox``, and ``mdptoolbox.mdp.ValueIteration(P, R, discount).run()`` and
``mdptoolbox.example.forest()`` work as before, with an optional ``persistence=``.
"""
from . import example, mdp

__all__ = ["example", "mdp"]
