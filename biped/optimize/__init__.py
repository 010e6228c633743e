"""Optimisers for any objective ``f: R^n -> R``, behind one front.

* :mod:`biped.optimize.powell`: the paper's Powell method and its parabolic
  bracketing line search (section IV.A, Fig. 3), written to be read.
* :mod:`biped.optimize.backends`: :func:`minimize` and the registry
  :data:`METHODS` (the paper's Powell, SciPy's Powell and Nelder-Mead, CMA-ES,
  random search).
* :mod:`biped.optimize.result`: the one :class:`Result` type they all return.

This package knows nothing about robots: it imports only :mod:`biped.errors`.
"""

from biped.optimize import powell
from biped.optimize.backends import METHODS, Generation, Method, minimize
from biped.optimize.result import Result, best_so_far

__all__ = ["METHODS", "Generation", "Method", "Result", "best_so_far", "minimize", "powell"]
