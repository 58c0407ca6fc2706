"""Study-level analyses: computations that combine several tools into one of the
dissertation's comparisons (they sit above the tools and may import any of them).

- :mod:`.elasticity` -- Fig. 1.3: a rigid-model plan against the elastic-aware optimal
  plan, both run open loop on the full elastic model
  (:func:`~.elasticity.elasticity_comparison`).
"""

from .elasticity import ElasticityComparison, elasticity_comparison

__all__ = ["ElasticityComparison", "elasticity_comparison"]
