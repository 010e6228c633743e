"""Evaluation engines: run one function over a batch of items, in order.

Pick one by name with :func:`make_evaluator` ("serial", "process" or "ray")
and use it as a context manager::

    from biped.evaluate import make_evaluator

    with make_evaluator("process", fn, workers=4) as evaluator:
        results = evaluator.map(items)  # == [fn(item) for item in items]

``serial.py`` is the reference loop, ``process.py`` a local process pool (the
default), ``ray.py`` a Ray instance or cluster; ``base.py`` holds the
interface they share.  Ray is optional (``pip install 'biped[ray]'``) and is
imported only when a Ray evaluator is created.
"""

from biped.evaluate.base import Evaluator
from biped.evaluate.process import ProcessEvaluator
from biped.evaluate.ray import RayEvaluator
from biped.evaluate.registry import DEFAULT_KIND, EVALUATOR_KINDS, make_evaluator
from biped.evaluate.serial import SerialEvaluator

__all__ = [
    "DEFAULT_KIND",
    "EVALUATOR_KINDS",
    "Evaluator",
    "ProcessEvaluator",
    "RayEvaluator",
    "SerialEvaluator",
    "make_evaluator",
]

