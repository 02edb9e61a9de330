"""The AEC face: PettingZoo's ``parallel_to_aec`` wrapper with each action checked on its turn.

``parallel_to_aec_wrapper`` stores each agent's action and steps the parallel
environment after the last agent of the cycle: a bad ego action would only fail
on the opponent's turn, and then again at every later step, since the stored
action stays. Here a bad action raises on its own agent's turn and is not stored,
so that agent can act again.
"""

from __future__ import annotations

from typing import Any

from pettingzoo.utils.conversions import parallel_to_aec_wrapper


class CheckedParallelToAEC(parallel_to_aec_wrapper):
    """``parallel_to_aec_wrapper`` of :class:`gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv`
    whose ``step`` checks the action first (:meth:`~gtp_env.envs.parallel.UnprotectedLeftTurnParallelEnv.check_action`).
    """

    def step(self, action: Any) -> None:
        agent = self.agent_selection
        if not (self.terminations[agent] or self.truncations[agent]):
            self.env.check_action(agent, action)  # ValueError: nothing stored, same turn
        super().step(action)
