"""FosterAC, the paper's online actor-critic (Table 1, Eq. 2-7), laid out as SB3 lays out an algorithm.

============================  ============================================================
module                        its one job
============================  ============================================================
``foster_ac.py``              :class:`FosterAC`, the algorithm on SB3's ``BaseAlgorithm``
``policies.py``               :class:`PlaceCellPolicy`: place cells, critic and actor weights
``equations.py``              Eq. 1-7 as small, plain numpy functions: the reference
``winner_step.py``            Table 1's winner-mode step: the one implementation FosterAC runs
============================  ============================================================
"""

from sb3_mac.foster_ac.foster_ac import FosterAC
from sb3_mac.foster_ac.policies import PlaceCellPolicy

__all__ = ["FosterAC", "PlaceCellPolicy"]
