"""apsolve from Python: factored-action MDPs with action persistence (docs/python.md).

Build a model from arrays (``model``, ``from_csr``) or a file (``load``; PRISM's and Storm's
explicit files and DRN: ``load_explicit``), then ``solve`` it with
AP-PI, AP-VI or a baseline of Section 3, ``evaluate`` or ``simulate`` a policy, ``compare`` the
methods, or ``check`` a property (``check(m, 'Pmax=? [ F "goal" ]')``). Everything runs in the C++ library (include/apsolve) with the GIL released;
``from apsolve import mdptoolbox`` gives pymdptoolbox's interface; ``from_gymnasium`` reads
Gymnasium's tabular environments and ``evaluate_stationary`` gives a learned policy's exact value.
"""
from ._apsolve import InputError, Model, ResourceError, __version__
from ._gymnasium import evaluate_stationary, from_gymnasium
from ._model import from_csr, load, load_explicit, model
from ._solve import (METHODS, Evaluation, IterationRecord, Progress, PropertyCheck, Result,
                     Simulation, check, compare, evaluate, simulate, solve, table)

__all__ = ["Model", "InputError", "ResourceError", "model", "from_csr", "from_gymnasium",
           "evaluate_stationary", "load", "load_explicit", "solve", "check", "PropertyCheck",
           "evaluate", "simulate", "compare", "table", "Result", "Evaluation", "Simulation",
           "IterationRecord", "Progress", "METHODS", "__version__"]
