"""One-shot training a step ahead: the envs in a worker process, the learner not waiting on them.

In one-shot mode every step ends its episode, so the observation the learner
acts on next is the reset of the next episode, which does not depend on the
action just taken (and the opponent's whole part of that episode does not
either: :mod:`gtp_env.envs.prepared`). Here

- :class:`PipelinedVecEnv` runs the envs in a worker process (or several), as a
  :class:`baselines.flat_vec_env.FlatVecEnv` with twin envs that prepare the
  next episodes; the worker sends the reset observations of the next episodes
  ahead (up to ``depth`` per env), then steps the actions as they come, and
  sends the rewards, dones and infos back;
- :class:`PipelinedPPO` collects a rollout without waiting on rewards: it sends
  a step's actions and acts at once on the next observations (already there),
  and at the end of the rollout reads every step's rewards, dones and infos and
  does SB3's per-step bookkeeping (callbacks, the episode-info buffer, the
  rollout buffer) step by step, in order.

The learner and the envs then run at the same time on two cores. The
transitions, the rollout buffer and the trained model are those of PPO on a
``FlatVecEnv``, bit for bit (``tests/baselines/test_pipeline.py``), with one
difference: the callbacks' ``on_step`` of a rollout run after its last step
(an evaluation every ``eval_freq`` steps sees the same policy; a callback that
stops training stops it at the end of the rollout).

``PipelinedVecEnv`` is also a plain ``VecEnv`` (``step_async`` + ``step_wait``),
for any algorithm, one round trip per step. The worker starts with ``spawn``
(torch in the learner makes ``fork`` unsafe), so the factory must be picklable;
an exception in the worker is raised in the learner with the worker's
traceback.
"""

from __future__ import annotations

import collections
import copy
import io
import multiprocessing as mp
import os
import pickle
import traceback
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import torch as th
from gymnasium import spaces
from stable_baselines3 import PPO
from stable_baselines3.common.utils import obs_as_tensor
from stable_baselines3.common.vec_env.base_vec_env import VecEnv, VecEnvIndices

DEPTH = 256
"""Episodes per env the worker prepares ahead of the learner: more than a PPO rollout's
steps per env, so that the worker prepares the next rollout's episodes while the learner
updates, and during the rollout only steps the actions (a record is about 35 kB)."""
UNREAD_STEP_BYTES = 16384
"""Most bytes of step messages the learner may have sent and the worker not read (under a
pipe's buffer): caps the depth for many envs."""
REPLY_TIMEOUT_S = 600.0
"""Longest wait for the worker's answer before the learner gives up [s]."""


_STEP = b"S"
"""First byte of a step message: the actions' raw bytes, not a pickle (pickles start 0x80)."""
_CONFIGS: dict[str, list[Any]] = {}
"""The scenario configs of each live PipelinedVecEnv in the learner, by its token."""


def _config_ref(token: str, index: int) -> Any:
    """Unpickles a config sent by reference (:func:`_config_by_reference`): the learner's own copy."""
    return _CONFIGS[token][index]


def _config_by_reference(token: str, configs: list[Any]) -> dict[type, Callable]:
    """The pickler ``dispatch_table`` of a worker's messages: the envs' scenario configs (in
    every info's scene) go by reference, their index in ``configs`` (a config is a few kB; a
    reference a few bytes, and no Python call per pickled object, as ``persistent_id``
    would make)."""
    from gtp_env.config import ScenarioConfig

    index = {id(c): i for i, c in enumerate(configs)}

    def reduce(cfg: Any) -> tuple:
        return _config_ref, (token, index[id(cfg)])

    return {ScenarioConfig: reduce}


def _dumps(msg: tuple, dispatch_table: dict[type, Callable]) -> bytes:
    buf = io.BytesIO()
    pickler = pickle.Pickler(buf, protocol=pickle.HIGHEST_PROTOCOL)
    pickler.dispatch_table = dispatch_table
    pickler.dump(msg)
    return buf.getvalue()


def _step_message(actions: np.ndarray) -> bytes:
    """A step's actions as raw bytes (the hot path; no pickle): ``_STEP dtype|shape|bytes``."""
    shape = ",".join(map(str, actions.shape))
    return b"".join(
        (_STEP, actions.dtype.str.encode(), b"|", shape.encode(), b"|", actions.tobytes())
    )


def _step_actions(message: bytes) -> np.ndarray:
    """The actions of a :func:`_step_message` (read-only)."""
    dtype, shape, raw = message[1:].split(b"|", 2)
    return np.frombuffer(raw, dtype=dtype.decode()).reshape(
        tuple(int(n) for n in shape.split(b",") if n)
    )


def _warm_up(flat: Any) -> None:
    """Load the compiled kernels (a few tenths of a second, once per process) while the
    learner sets up: one episode prepared and played on copies of the first env, so the
    envs themselves draw nothing."""
    preparer, player = copy.deepcopy(flat.preparers[0]), copy.deepcopy(flat.envs[0])
    player.start_prepared(preparer.prepare_episode(seed=0))
    space = player.action_space
    player.step(0 if isinstance(space, spaces.Discrete) else np.zeros(space.shape, space.dtype))


def _worker(conn: Any, factory: Callable[[], Any], depth: int, token: str) -> None:
    """The worker process: builds ``factory()`` (a FlatVecEnv with preparers) and serves."""
    try:
        flat = factory()
        configs = [e.cfg for e in flat.envs]
        dispatch_table = _config_by_reference(token, configs)

        def send(*msg: Any) -> None:
            conn.send_bytes(_dumps(msg, dispatch_table))

        conn.send_bytes(
            pickle.dumps(
                (
                    "ready",
                    flat.num_envs,
                    flat.observation_space,
                    flat.action_space,
                    flat.metadata,
                    configs,
                )
            )
        )
        _warm_up(flat)
        # the learner runs at most `depth` steps ahead of the worker; their messages must fit
        # in the pipe, or the learner could block sending while the worker blocks sending
        step_bytes = 64 + 8 * flat.num_envs * int(np.prod(flat.action_space.shape or (1,)))
        depth = max(1, min(depth, UNREAD_STEP_BYTES // step_bytes))
        started = False
        while True:
            if started and flat.episodes_ahead < depth and not conn.poll():
                send("obs", flat.prepare_ahead())
                continue
            data = conn.recv_bytes()
            if data[:1] == _STEP:
                cmd, arg = "step", _step_actions(data)
            else:
                cmd, arg = pickle.loads(data)
            if cmd == "step":
                if flat.episodes_ahead < 1:  # the auto-reset starts the next announced episode
                    send("obs", flat.prepare_ahead())
                flat.step_async(arg)
                obs, rewards, dones, infos = flat.step_wait()
                if not dones.all():
                    raise RuntimeError(
                        "PipelinedVecEnv needs episodes of one step (one-shot mode); an "
                        f"episode went on (dones {dones.tolist()})"
                    )
                send("result", rewards, dones, infos)
            elif cmd == "reset":
                obs = flat.reset()
                queued = flat.queued_observations()
                ahead = flat.episodes_ahead
                if any(len(q) != ahead for q in queued):
                    raise RuntimeError("PipelinedVecEnv: reset the envs alike (all seeded or none)")
                started = True
                send("reset", obs, [np.stack([q[k] for q in queued]) for k in range(ahead)])
            elif cmd == "call":
                name, args, kwargs = arg
                send("reply", getattr(flat, name)(*args, **kwargs))
            elif cmd == "close":
                flat.close()
                send("reply", None)
                return
            else:
                raise RuntimeError(f"unknown command {cmd!r}")
    except KeyboardInterrupt:
        return
    except BaseException:  # noqa: BLE001 (reported to the learner)
        try:
            conn.send_bytes(pickle.dumps(("error", traceback.format_exc())))
        except (BrokenPipeError, EOFError, OSError):
            pass


class _WorkerHandle:
    """The learner's end of one worker: its process, its pipe and what it sent ahead."""

    def __init__(self, ctx: Any, factory: Callable[[], Any], depth: int, token: str) -> None:
        self.conn, child = ctx.Pipe()
        self.token = token
        self.process = ctx.Process(target=_worker, args=(child, factory, depth, token), daemon=True)
        self.process.start()
        child.close()
        self.obs: collections.deque[np.ndarray] = collections.deque()  # sent ahead
        self.results: collections.deque[tuple] = collections.deque()
        self.closed = False

    def receive(self) -> tuple:
        """The next message (an error of the worker is raised here)."""
        if not self.conn.poll(REPLY_TIMEOUT_S):
            raise RuntimeError(f"PipelinedVecEnv: no answer from the worker in {REPLY_TIMEOUT_S} s")
        try:
            data = self.conn.recv_bytes()
        except (EOFError, OSError) as err:
            self.process.join(1.0)
            self.closed = True
            raise RuntimeError(
                f"PipelinedVecEnv: the worker process died (exit code {self.process.exitcode}; "
                "its error, if any, is printed above). A script that starts training must "
                "guard it with `if __name__ == '__main__':` (the worker is started with "
                "multiprocessing's spawn), or train with vec_env 'flat'"
            ) from err
        msg = pickle.loads(data)
        if msg[0] == "error":
            self.closed = True
            raise RuntimeError(f"PipelinedVecEnv: the worker failed:\n{msg[1]}")
        return msg

    def wait(self, kind: str) -> tuple:
        """Read messages until one of ``kind``, keeping the observations and results met."""
        while True:
            msg = self.receive()
            if msg[0] == kind:
                return msg
            if msg[0] == "obs":
                self.obs.append(msg[1])
            elif msg[0] == "result":
                self.results.append(msg[1:])

    def next_obs(self) -> np.ndarray:
        while not self.obs:
            self.obs.append(self.wait("obs")[1])
        return self.obs.popleft()

    def next_result(self) -> tuple:
        if not self.results:
            self.results.append(self.wait("result")[1:])
        return self.results.popleft()

    def call(self, name: str, *args: Any, **kwargs: Any) -> Any:
        self.conn.send(("call", (name, args, kwargs)))
        return self.wait("reply")[1]

    def close(self) -> None:
        if not self.closed:
            self.closed = True
            try:
                self.conn.send(("close", None))
                self.wait("reply")
            except (RuntimeError, BrokenPipeError, OSError):
                pass
        self.process.join(5.0)
        if self.process.is_alive():
            self.process.terminate()
        self.conn.close()
        _CONFIGS.pop(self.token, None)


class PipelinedVecEnv(VecEnv):
    """One-shot envs stepped in worker processes, observations sent ahead (module docstring).

    Args:
        factories: one picklable callable per worker, each returning a
            :class:`~baselines.flat_vec_env.FlatVecEnv` with ``preparers``; the envs are
            those of the workers in order (worker 0's first).
        depth: episodes per env a worker prepares ahead (:data:`DEPTH`).
    """

    def __init__(self, factories: Sequence[Callable[[], Any]], depth: int = DEPTH) -> None:
        if not factories:
            raise ValueError("PipelinedVecEnv needs at least one worker factory")
        if depth < 1:
            raise ValueError(f"depth must be >= 1 episode ahead, got {depth}")
        ctx = mp.get_context("spawn")
        base = f"{os.getpid()}-{id(self)}"
        self._workers = [
            _WorkerHandle(ctx, f, depth, f"{base}-{w}") for w, f in enumerate(factories)
        ]
        self._pending: collections.deque[np.ndarray | None] = collections.deque()
        self._slices, lo = [], 0
        try:
            for w in self._workers:
                _, n, obs_space, act_space, metadata, _CONFIGS[w.token] = w.wait("ready")
                self._slices.append(slice(lo, lo + n))
                lo += n
        except BaseException:
            self.close()
            raise
        super().__init__(lo, obs_space, act_space)
        self.metadata = metadata

    def _worker_of(self, index: int) -> tuple[_WorkerHandle, int]:
        for w, sl in zip(self._workers, self._slices, strict=True):
            if sl.start <= index < sl.stop:
                return w, index - sl.start
        raise IndexError(f"env index {index} out of range for {self.num_envs} envs")

    # ------------------------------------------------------------------ VecEnv API

    def reset(self) -> np.ndarray:
        while self._pending:  # steps sent and not read: read and drop them
            self.step_wait()
        for w in self._workers:
            w.conn.send(("reset", None))
        obs = []
        for w in self._workers:
            msg = w.wait("reset")
            w.obs.clear()  # the observations sent before the reset are stale
            w.obs.extend(msg[2])
            obs.append(msg[1])
        self._reset_seeds()
        self._reset_options()
        return np.concatenate(obs)

    def step_async(self, actions: np.ndarray) -> None:
        a = np.ascontiguousarray(actions)
        for w, sl in zip(self._workers, self._slices, strict=True):
            w.conn.send_bytes(_step_message(a[sl]))
        self._pending.append(None)

    def _observations(self) -> np.ndarray:
        parts = [w.next_obs() for w in self._workers]
        return parts[0] if len(parts) == 1 else np.concatenate(parts)

    def next_observations(self) -> np.ndarray:
        """The observations after the last step sent (the next episodes' resets), without
        waiting for that step's results."""
        if not self._pending or self._pending[-1] is not None:
            raise RuntimeError("next_observations() after step_async(), once per step")
        self._pending[-1] = obs = self._observations()
        return obs.copy()

    def step_wait(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[dict[str, Any]]]:
        """The oldest step sent: ``(observations after it, rewards, dones, infos)``."""
        if not self._pending:
            raise RuntimeError("step_wait() without step_async()")
        if self._pending[0] is None:  # its observations were not taken yet
            self._pending[0] = self._observations()
        results = [w.next_result() for w in self._workers]
        obs = self._pending.popleft()
        if len(results) == 1:
            return obs, *results[0]
        rewards = np.concatenate([r[0] for r in results])
        dones = np.concatenate([r[1] for r in results])
        return obs, rewards, dones, [info for r in results for info in r[2]]

    def seed(self, seed: int | None = None) -> list[int | None]:
        seeds = super().seed(seed)  # a None seed is drawn here, as in FlatVecEnv
        for w, sl in zip(self._workers, self._slices, strict=True):
            w.call("seed", seeds[sl.start])  # FlatVecEnv.seed: seed + index within its slice
        return seeds

    def set_options(self, options: list[dict] | dict | None = None) -> None:
        for w, sl in zip(self._workers, self._slices, strict=True):
            w.call("set_options", options[sl] if isinstance(options, list) else options)

    def close(self) -> None:
        for w in self._workers:
            w.close()

    def _each(self, indices: VecEnvIndices, name: str, *args: Any, **kwargs: Any) -> list[Any]:
        """``FlatVecEnv.<name>(*args, indices=[i], **kwargs)`` for each env index, in order."""
        out = []
        for i in self._get_indices(indices):
            w, local = self._worker_of(i)
            out.extend(w.call(name, *args, indices=[local], **kwargs))
        return out

    def get_attr(self, attr_name: str, indices: VecEnvIndices = None) -> list[Any]:
        return self._each(indices, "get_attr", attr_name)

    def set_attr(self, attr_name: str, value: Any, indices: VecEnvIndices = None) -> None:
        for i in self._get_indices(indices):
            w, local = self._worker_of(i)
            w.call("set_attr", attr_name, value, indices=[local])

    def env_method(
        self,
        method_name: str,
        *method_args: Any,
        indices: VecEnvIndices = None,
        **method_kwargs: Any,
    ) -> list[Any]:
        return self._each(indices, "env_method", method_name, *method_args, **method_kwargs)

    def env_is_wrapped(self, wrapper_class: type, indices: VecEnvIndices = None) -> list[bool]:
        return self._each(indices, "env_is_wrapped", wrapper_class)

    def get_images(self) -> list[np.ndarray | None]:
        return [image for w in self._workers for image in w.call("get_images")]


def pipelined_env(env: VecEnv) -> PipelinedVecEnv | None:
    """The :class:`PipelinedVecEnv` under ``env``'s VecEnv wrappers, if each wrapper between
    defines ``next_observations`` itself (as :class:`baselines.wrappers.VecEnvTimer`); else
    None. A wrapper that does not (``VecNormalize``, say) would pass the observations on
    untouched through SB3's attribute forwarding."""
    while not isinstance(env, PipelinedVecEnv):
        if not hasattr(type(env), "next_observations"):
            return None
        env = env.venv
    return env


class PipelinedPPO(PPO):
    """PPO whose rollouts do not wait on rewards, on a :class:`PipelinedVecEnv` (module
    docstring); on any other VecEnv it is PPO. Saved models load with ``PPO.load``."""

    def collect_rollouts(self, env, callback, rollout_buffer, n_rollout_steps) -> bool:
        if pipelined_env(env) is None:
            return super().collect_rollouts(env, callback, rollout_buffer, n_rollout_steps)
        assert self._last_obs is not None, "No previous observation was provided"
        self.policy.set_training_mode(False)
        rollout_buffer.reset()
        if self.use_sde:
            self.policy.reset_noise(env.num_envs)
        callback.on_rollout_start()
        sent = []  # (obs, actions, values, log_probs) of each step, in order
        for n_steps in range(n_rollout_steps):
            if self.use_sde and self.sde_sample_freq > 0 and n_steps % self.sde_sample_freq == 0:
                self.policy.reset_noise(env.num_envs)
            with th.no_grad():
                actions, values, log_probs = self.policy(obs_as_tensor(self._last_obs, self.device))
            actions = actions.cpu().numpy()
            clipped_actions = actions
            if isinstance(self.action_space, spaces.Box):
                if self.policy.squash_output:
                    clipped_actions = self.policy.unscale_action(clipped_actions)
                else:
                    clipped_actions = np.clip(
                        actions, self.action_space.low, self.action_space.high
                    )
            env.step_async(clipped_actions)
            sent.append((self._last_obs, actions, values, log_probs))
            self._last_obs = env.next_observations()
        # the results, step by step: SB3's OnPolicyAlgorithm.collect_rollouts after env.step
        for last_obs, actions, values, log_probs in sent:
            new_obs, rewards, dones, infos = env.step_wait()
            self.num_timesteps += env.num_envs
            callback.update_locals(locals())
            if not callback.on_step():
                return False
            self._update_info_buffer(infos, dones)
            if isinstance(self.action_space, spaces.Discrete):
                actions = actions.reshape(-1, 1)
            for idx, done in enumerate(dones):
                if (
                    done
                    and infos[idx].get("terminal_observation") is not None
                    and infos[idx].get("TimeLimit.truncated", False)
                ):
                    terminal_obs = self.policy.obs_to_tensor(infos[idx]["terminal_observation"])[0]
                    with th.no_grad():
                        terminal_value = self.policy.predict_values(terminal_obs)[0]
                    rewards[idx] += self.gamma * terminal_value
            rollout_buffer.add(
                last_obs, actions, rewards, self._last_episode_starts, values, log_probs
            )
            self._last_episode_starts = dones
        with th.no_grad():
            values = self.policy.predict_values(obs_as_tensor(new_obs, self.device))
        rollout_buffer.compute_returns_and_advantage(last_values=values, dones=dones)
        callback.update_locals(locals())
        callback.on_rollout_end()
        return True
