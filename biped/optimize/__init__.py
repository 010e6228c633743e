"""Optimisers for any objective ``f: R^n -> R``, behind one ask/tell shape and one loop.

* :mod:`biped.optimize.base`: the :class:`Optimizer` shape (ask, tell, stop,
  result), after pycma's ``purecma``.
* :mod:`biped.optimize.loop`: :func:`run`, the one loop that drives any of
  them: evaluation (any batch evaluator), memo, budget, journal, callback.
* :mod:`biped.optimize.powell`: the paper's Powell method and its parabolic
  bracketing line search (section IV.A, Fig. 3), written to be read.
* :mod:`biped.optimize.population`: CMA-ES (pycma) and random search.
* :mod:`biped.optimize.scipy_methods`: SciPy's Powell and Nelder-Mead.
* :mod:`biped.optimize.methods`: the registry :data:`METHODS` (add a method
  with :func:`register`) and the SciPy-style front :func:`minimize`.
* :mod:`biped.optimize.params`: options checked against a method's frozen
  params dataclass (:class:`~biped.optimize.powell.PowellParams`,
  :class:`~biped.optimize.population.CMAParams`, ...), where each of its
  constants is declared once, with its unit and meaning.
* :mod:`biped.optimize.result`: the one :class:`Result` type they all return.

This package knows nothing about robots: it imports only :mod:`biped.errors`
and :mod:`biped.settings`.
"""

from biped.optimize import powell
from biped.optimize.base import Generation, Optimizer
from biped.optimize.loop import run
from biped.optimize.methods import METHODS, Method, make_optimizer, minimize, register
from biped.optimize.result import Result, best_so_far

__all__ = [
    "METHODS",
    "Generation",
    "Method",
    "Optimizer",
    "Result",
    "best_so_far",
    "make_optimizer",
    "minimize",
    "powell",
    "register",
    "run",
]
