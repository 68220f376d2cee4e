"""The batched environment, with Gymnasium's spaces and autoreset mode."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.spaces import Box, MultiDiscrete

from fmaac import _fmaac

try:
    from gymnasium.vector import AutoresetMode

    _NEXT_STEP: Any = AutoresetMode.NEXT_STEP
except ImportError:  # gymnasium < 1.1 names the mode by string
    _NEXT_STEP = "NextStep"


class VecEnv(_fmaac.VecEnv):
    """``num_envs`` environments of one config stepped together in Rust.

    ``reset()`` gives ``obs (E, N, D)``; ``step(actions)`` with ``actions
    (E, N)`` integers gives ``(obs, rewards (E, N), terminated (E,),
    truncated (E,), infos)``. The arrays are allocated once and overwritten
    by every call: copy what you keep. Autoreset is Gymnasium's next-step
    mode (``metadata["autoreset_mode"]``): the call after an episode's last
    step resets that environment, ignoring its action. Finished episodes'
    metrics are in ``infos["episode"]`` (arrays, valid where
    ``infos["_episode"]``). Environment ``i`` plays seeds ``seed + i``,
    ``seed + i + E``, ...
    """

    metadata = {"autoreset_mode": _NEXT_STEP}

    def __init__(self, num_envs: int, config: dict | None = None, seed: int = 0, threads: int | None = None, **overrides: Any):
        n, d = self.num_agents, self.obs_dim
        low, high = self.obs_bounds()
        self.single_observation_space = Box(np.tile(low, (n, 1)), np.tile(high, (n, 1)), dtype=np.float32)
        self.single_action_space = MultiDiscrete(np.full(n, _fmaac.NUM_ACTIONS))
        self.observation_space = Box(
            np.broadcast_to(low, (num_envs, n, d)), np.broadcast_to(high, (num_envs, n, d)), dtype=np.float32
        )
        self.action_space = MultiDiscrete(np.full((num_envs, n), _fmaac.NUM_ACTIONS))

    def close(self) -> None:
        pass

    def __reduce__(self) -> tuple[Any, ...]:
        # By value: a VecEnv of the same size, config and thread count, then
        # every environment's state and the last returned arrays. So
        # pickle, copy.copy and copy.deepcopy give a VecEnv that steps on
        # exactly as this one would.
        return (_restore, (type(self), self.num_envs, self.config, self.threads, self._snapshot()))


def _restore(cls: type, num_envs: int, config: dict, threads: int, state: bytes) -> VecEnv:
    """Rebuilds a pickled :class:`VecEnv` (see ``VecEnv.__reduce__``)."""
    env = cls(num_envs, config, threads=threads)
    env._restore(state)
    return env
