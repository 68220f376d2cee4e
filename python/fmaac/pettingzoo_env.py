"""The environment as a PettingZoo ``ParallelEnv``."""

from __future__ import annotations

from typing import Any

import gymnasium
import numpy as np
from gymnasium.spaces import Box, Discrete
from pettingzoo.utils.env import ParallelEnv as _PettingZooParallelEnv

from fmaac._fmaac import NUM_ACTIONS, Env


def parallel_env(config: dict | None = None, render_mode: str | None = None, **overrides: Any) -> ParallelEnv:
    """A PettingZoo ``ParallelEnv`` of the delivery scene.

    ``config`` is a dict of ``EnvConfig`` fields (``num_agents``,
    ``num_buildings``, ``map_size``, ``max_small``, ``max_big``,
    ``episode_len``, ``radar_slots``, ``obs_scaling``, ``arena_margin``,
    ``motor_cutoff``, ``pair_drives_cube``); keyword
    overrides win over it, missing fields keep the paper's defaults.
    ``render_mode="rgb_array"`` makes ``render()`` return a top-down
    picture.
    """
    return ParallelEnv(config, render_mode=render_mode, **overrides)


class ParallelEnv(_PettingZooParallelEnv):
    """UAVs ``uav_0 .. uav_{n-1}`` deliver cargo; every UAV acts every step.

    Observations are float32 vectors (ray-cast 27 | INS 9 | RADAR), actions
    ``Discrete(7)``. Nothing ends an episode early: at ``episode_len`` every
    agent is truncated (not terminated), ``agents`` empties, and each agent's
    info holds the episode's metrics under ``"episode"`` (score, small, big,
    movement, collisions, score_per_1000m, ..., and the agent's own return
    ``"r"`` and length ``"l"``, Gymnasium's names for them). ``state()`` is every UAV's
    observation concatenated, for centralised critics.
    """

    metadata = {"name": "fmaac_v0", "render_modes": ["rgb_array"], "render_fps": 50, "is_parallelizable": True}

    def __init__(self, config: dict | None = None, render_mode: str | None = None, **overrides: Any):
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        self.render_mode = render_mode
        self._env = Env(config, **overrides)
        n = self._env.num_agents
        self.possible_agents = [f"uav_{i}" for i in range(n)]
        self.agents: list[str] = []
        low, high = self._env.obs_bounds()
        self.observation_spaces = {a: Box(low, high, dtype=np.float32) for a in self.possible_agents}
        self.action_spaces = {a: Discrete(NUM_ACTIONS) for a in self.possible_agents}
        self.state_space = Box(np.tile(low, n), np.tile(high, n), dtype=np.float32)
        self._index = {a: i for i, a in enumerate(self.possible_agents)}
        self._actions = np.zeros(n, dtype=np.int64)
        self._seeds: np.random.Generator | None = None

    @property
    def env(self) -> Env:
        """The underlying :class:`fmaac.Env` (arrays in and out)."""
        return self._env

    def observation_space(self, agent: str) -> Box:
        return self.observation_spaces[agent]

    def action_space(self, agent: str) -> Discrete:
        return self.action_spaces[agent]

    def reset(self, seed: int | None = None, options: dict | None = None):
        """Starts an episode. ``reset(seed=s)`` plays the layout and cargo of
        seed ``s`` (the same episode as ``trainer eval --seed s``); later
        ``reset()`` calls draw their seeds from a generator seeded by ``s``."""
        if seed is not None:
            if not 0 <= int(seed) < 2**64:
                raise ValueError(f"seed must be a non-negative integer below 2**64, got {seed}")
            self._seeds = np.random.default_rng(int(seed))
            episode_seed = int(seed)
        else:
            if self._seeds is None:
                self._seeds = np.random.default_rng()
            episode_seed = int(self._seeds.integers(0, 2**63))
        obs = self._env.reset(episode_seed)
        self.agents = self.possible_agents[:]
        return {a: obs[i] for i, a in enumerate(self.agents)}, {a: {} for a in self.agents}

    def step(self, actions: dict):
        if not self.agents:
            raise RuntimeError("the episode is over (or not started): call reset()")
        if len(actions) != len(self.agents) or any(a not in self._index for a in actions):
            missing = [a for a in self.agents if a not in actions]
            unknown = [a for a in actions if a not in self._index]
            raise ValueError(f"actions must hold one action per agent; missing {missing}, unknown {unknown}")
        for a, act in actions.items():
            if type(act) is not int or not 0 <= act < NUM_ACTIONS:
                act = _action(a, act)
            self._actions[self._index[a]] = act
        obs, rewards, done = self._env.step(self._actions)
        agents = self.agents
        observations = {a: obs[i] for i, a in enumerate(agents)}
        reward_dict = dict(zip(agents, rewards.tolist()))
        terminations = dict.fromkeys(agents, False)
        truncations = dict.fromkeys(agents, done)
        if done:
            metrics = self._env.metrics()
            # "r" (the agent's own return) and "l" (steps) as Gymnasium's
            # RecordEpisodeStatistics and SB3's Monitor name them: SB3 reads
            # them from any info's "episode" (SuperSuit's vector env).
            returns = metrics["returns"]
            infos = {
                a: {"episode": {**metrics, "r": float(returns[i]), "l": int(metrics["steps"])}}
                for i, a in enumerate(agents)
            }
            self.agents = []
        else:
            infos = {a: {} for a in agents}
        return observations, reward_dict, terminations, truncations, infos

    def state(self) -> np.ndarray:
        return self._env.state()

    def render(self):
        if self.render_mode is None:
            gymnasium.logger.warn("render() was called without render_mode; use parallel_env(render_mode='rgb_array')")
            return None
        return self._env.render()

    def close(self):
        pass


def _action(agent: str, act: Any) -> int:
    """One agent's action as an int in range, or a ValueError naming it."""
    try:
        value = int(np.asarray(act).item()) if not isinstance(act, int) else act
    except (TypeError, ValueError):
        raise ValueError(f"{agent}: an action must be an integer in 0..{NUM_ACTIONS - 1}, got {act!r}") from None
    if isinstance(act, (float, np.floating)) or not 0 <= value < NUM_ACTIONS:
        raise ValueError(f"{agent}: an action must be an integer in 0..{NUM_ACTIONS - 1}, got {act!r}")
    return value
