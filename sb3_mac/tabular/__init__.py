"""Tabular baselines on the node index, as SB3 algorithms: the learners a tabular-RL reviewer compares first.

============================  ==========================================================================
module                        its one job
============================  ==========================================================================
``states.py``                 :class:`NodeIndex`: the one rule from observations to table rows
``policies.py``               :class:`TabularPolicy`: the Q-table as an SB3 policy (greedy ``predict``)
``model.py``                  :class:`TransitionModel`: the transitions seen, per state-action
``updates.py``                every update equation, epsilon-greedy and value iteration (numba if installed)
``base.py``                   :class:`TabularAlgorithm`: the shared ``BaseAlgorithm`` (learn loop, logging, save/load)
``q_learning.py``             :class:`QLearning`: one-step Q-learning, optimistic initial table
``q_lambda.py``               :class:`QLambda`: Watkins's Q(lambda), traces cut after exploratory actions
``dyna_q.py``                 :class:`DynaQ`: Tabular Dyna-Q with ``planning_steps`` updates per env step
``rmax.py``                   :class:`RMax`: R-max-style optimistic model-based planning
============================  ==========================================================================

:data:`ALGOS` names them as the zoo does (``rl_zoo3.ALGOS[name] = cls``); docs/tabular.md states their settings.
"""

from sb3_mac.tabular.base import TabularAlgorithm
from sb3_mac.tabular.dyna_q import DynaQ
from sb3_mac.tabular.model import TransitionModel
from sb3_mac.tabular.policies import TabularPolicy
from sb3_mac.tabular.q_lambda import QLambda
from sb3_mac.tabular.q_learning import OPTIMISTIC_Q, QLearning
from sb3_mac.tabular.rmax import KNOWN_THRESHOLD, R_MAX, RMax
from sb3_mac.tabular.states import NodeIndex

#: The zoo names of the tabular learners (``python -m sb3_mac.train --algo <name>`` once registered).
ALGOS: dict[str, type[TabularAlgorithm]] = {
    "q_learning": QLearning,
    "q_lambda": QLambda,
    "dyna_q": DynaQ,
    "rmax": RMax,
}

__all__ = [
    "ALGOS",
    "KNOWN_THRESHOLD",
    "OPTIMISTIC_Q",
    "R_MAX",
    "DynaQ",
    "NodeIndex",
    "QLambda",
    "QLearning",
    "RMax",
    "TabularAlgorithm",
    "TabularPolicy",
    "TransitionModel",
]
