"""pymdptoolbox's exception classes (``mdptoolbox.error``), raised by ``util.check`` and
``util.checkSquareStochastic``.

As in pymdptoolbox, ``str(e)`` is the repr of ``e.message``, which starts with
"PyMDPToolbox - ". The solver classes raise them from util.check (unless skip_check=True);
what passes it and is still wrong gets the library's ValueError, which names the index.
"""

__all__ = ["Error", "InvalidError", "NonNegativeError", "SquareError", "StochasticError"]


class Error(ValueError):
    """Base class of the toolbox's exceptions (an Exception, as in pymdptoolbox, and here also
    a ValueError, what apsolve raises for every other bad array)."""

    default_msg = ""

    def __init__(self, msg=None):
        msg = self.default_msg if msg is None else msg
        super().__init__(msg)
        self.message = "PyMDPToolbox - " + msg

    def __str__(self):
        return repr(self.message)


class InvalidError(Error):
    """P and R do not describe an MDP (shapes, counts of states or actions)."""

    def __init__(self, msg):
        super().__init__(msg)


class NonNegativeError(Error):
    """A transition matrix has a negative entry."""

    default_msg = "The transition probability matrix is negative."


class SquareError(Error):
    """A transition matrix is not square."""

    default_msg = "The transition probability matrix is not square."


class StochasticError(Error):
    """A row of a transition matrix does not sum to one."""

    default_msg = "The transition probability matrix is not stochastic."
