"""``srlvic/SRLWalk-v0``: learn the hip impedance of the SRL while it walks with its user.

An episode is one walk (a recording at a speed) on the compiled closed loop
(:mod:`srlvic.sim.compiled`): every ``ticks_per_step`` control ticks the policy sets the hip's
impedance candidate ``(K, B)`` (or its change), which goes through the controller's stability
guard like the schedule's candidate would; the rest of the controller (knee PID, torso term,
saturation, the MIT command of the hardware's drives) and the plant run as in a simulation.

- **Observation** (:data:`OBS_NAMES`): what the controller measures at the last tick of the step —
  joint angles and rates, the reference angles and rates, the torso IMU (orientation, velocity,
  acceleration), the foot force — the phase source's label (one-hot) and the time since it
  changed, and the impedance in use. A dropped reading (sensor dropout) shows as 0.
- **Reward** (:class:`RewardWeights`): per step, ``w_support · mean(s)/F₀ − w_jerk · rms(s̈)/J₀
  − w_tracking · rms(q_d − q)/e₀ − w_torque · rms(τ)/τ₀`` over the step's ticks, ``s`` the
  interaction (support) force, ``s̈`` its second difference over 10 ms. The default weights are the paper's
  trade-off: support the user (high force in stance) without impact (low jerk at touchdown).
- **Reset**: ``reset(seed=, options={"recording": ..., "speed": ...})`` picks a walk (default: at
  random from :attr:`EnvParams.recordings` and :attr:`EnvParams.speeds`).

:class:`SRLWalkVectorEnv` steps many walks in one compiled call, parallel over cores.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

import gymnasium as gym
import numpy as np
import numpy.typing as npt
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from pydantic import Field

from srlvic.control import compiled as cc
from srlvic.control.schedule import SigmoidSchedule
from srlvic.experiment.config import DEFAULT_PROFILE
from srlvic.parameters import Params

Array = npt.NDArray[np.float64]

OBS_NAMES: tuple[str, ...] = (
    "q_hip", "q_knee", "v_hip", "v_knee", "q_d_hip", "q_d_knee", "v_d_hip", "v_d_knee",
    "torso_qx", "torso_qy", "torso_qz", "torso_qw", "torso_vx", "torso_vy", "torso_vz",
    "torso_wx", "torso_wy", "torso_wz", "torso_ax", "torso_ay", "torso_az", "torso_alx",
    "torso_aly", "torso_alz", "f_foot", "phase_SW", "phase_CM", "phase_ST", "t_phase", "K", "B",
)  # fmt: skip
"""Observation entries, in order (SI units)."""


class RewardWeights(Params):
    """Weights and scales of the reward terms."""

    support: float = 1.0
    """Weight of the mean support force over ``force_scale`` [-]."""
    jerk: float = 1.0
    """Weight of the RMS second derivative of the support force over ``jerk_scale`` [-]."""
    tracking: float = 0.5
    """Weight of the RMS joint tracking error over ``tracking_scale`` [-]."""
    torque: float = 0.1
    """Weight of the RMS joint torque over ``torque_scale`` [-]."""
    force_scale: float = Field(10.0, gt=0.0)
    """[N]"""
    jerk_scale: float = Field(1e5, gt=0.0)
    """[N/s²]"""
    jerk_ticks: int = Field(10, ge=1, le=100)
    """Stencil of the second difference ``(s[i] − 2 s[i−h] + s[i−2h]) / (h dt)²`` [ticks]: 10 ms,
    about the metrics' 21 ms Savitzky–Golay window, so it measures the force's shape, not its
    contact chatter."""
    tracking_scale: float = Field(0.1, gt=0.0)
    """[rad]"""
    torque_scale: float = Field(50.0, gt=0.0)
    """[N·m]"""


class EnvParams(Params):
    """Settings of :class:`SRLWalkEnv`."""

    profile: str = DEFAULT_PROFILE
    """Hardware profile: the library's default hardware (``cubemars``: a policy learned on it
    meets the drives, strap and moving user it would meet on the robot), or ``ideal`` (the rigid
    robot of the first release, about 8× faster to simulate, for quick experiments)."""
    config: str | None = None
    """A configuration file (TOML) applied over the profile."""
    recordings: tuple[str, ...] = ("normative",)
    """Walks to pick from: ``normative`` (the bundled gait) or gait files."""
    speeds: tuple[float, ...] = (0.4, 0.556, 0.8)
    """Walking speeds to pick from [m/s] (the normative gait; files walk at their own speed)."""
    episode_s: float = Field(10.0, gt=0.0, le=600.0)
    """Length of an episode [s]."""
    ticks_per_step: int = Field(10, ge=1, le=10_000)
    """Control ticks per environment step (10: the policy acts at 100 Hz)."""
    action: Literal["absolute", "delta"] = "absolute"
    """The action is the candidate ``(K, B)``, or its change per step."""
    phase_source: Literal["rule", "network"] = "rule"
    """Phase source whose label the observation carries."""
    reward: RewardWeights = Field(default_factory=RewardWeights)


class _Walks:
    """Prepared walks by (recording, speed), made once each (preparing costs seconds)."""

    def __init__(self, params: EnvParams) -> None:
        from srlvic.experiment.config import load_config

        self.params = params
        over: dict[str, Any] = {
            "hardware": {"profile": params.profile},
            "simulation": {"duration": params.episode_s},
        }
        self.base = load_config(params.config, over)
        self._cache: dict[tuple[str, float], Any] = {}

    def get(self, recording: str, speed: float) -> Any:
        from srlvic.experiment.assemble import prepare

        key = (recording, float(speed))
        if key not in self._cache:
            gait: dict[str, Any] = {"speed_m_s": float(speed)}
            if recording != "normative":
                gait["file"] = str(Path(recording))
            cfg = self.base.replace(gait=self.base.gait.replace(**gait))
            self._cache[key] = prepare(cfg)
        return self._cache[key]


def _bounds(cfg: Any) -> tuple[Array, Array]:
    lo, hi = cfg.controller.low, cfg.controller.high
    return (
        np.array([0.5 * min(lo.K, hi.K), 0.5 * min(lo.B, hi.B)]),
        np.array([max(lo.K, hi.K), max(lo.B, hi.B)]),
    )


class _Episode:
    """One walk under way: its packed compiled run and the policy's impedance."""

    def __init__(self, walks: _Walks, rng: np.random.Generator, options: dict[str, Any]) -> None:
        from srlvic.experiment.assemble import make_controller
        from srlvic.sim import compiled

        p = walks.params
        recording = str(options.get("recording", p.recordings[rng.integers(len(p.recordings))]))
        speed = float(options.get("speed", p.speeds[rng.integers(len(p.speeds))]))
        prep = walks.get(recording, speed)
        cfg = prep.config
        cfg = cfg.replace(controller=cfg.controller.replace(phase_source=p.phase_source))
        ctrl = make_controller(cfg, prep.controller_model, "vic")
        sc = prep.scenario
        n = min(sc.n_ticks, round(p.episode_s / sc.dt))
        seed = int(options.get("sensor_seed", rng.integers(2**31 - 1)))
        self.packed = compiled.pack(sc, ctrl, seed, n)
        self.packed.ccfg[cc.C_EXTERNAL] = 1.0
        self.lo, self.hi = _bounds(cfg)
        self.K, self.B = float(cfg.controller.low.K), float(cfg.controller.low.B)
        self.recording, self.speed, self.seed = recording, speed, seed
        self.weight = float(np.linalg.norm(sc.srl_model.gravity))
        self.dt = sc.dt

    def set_action(self, action: Array, mode: str) -> None:
        a = np.asarray(action, dtype=float).reshape(2)
        if mode == "delta":
            a = np.array([self.K, self.B]) + a
        a = np.clip(a, self.lo, self.hi)
        self.K, self.B = float(a[0]), float(a[1])
        cst = self.packed.cst
        cst[cc.S_EXT_K] = self.K
        cst[cc.S_EXT_B] = self.B

    def observation(self) -> Array:
        pk = self.packed
        m = pk.meas
        i = max(0, pk.done - 1)
        cst = pk.cst
        phase = int(cst[cc.S_I_PHASE])
        obs = np.concatenate(
            [
                m[1:5],
                pk.q_d[i],
                pk.v_d[i],
                m[8:12],
                m[12:24],
                m[24:25],
                np.eye(3)[phase],
                [max(0.0, m[0] - cst[cc.S_TSWITCH]), cst[cc.S_I_K], cst[cc.S_I_B]],
            ]
        )
        return np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)

    def reward(self, i0: int, i1: int, w: RewardWeights) -> tuple[float, dict[str, float]]:
        L = self.packed.L
        from srlvic.sim.compiled import COLUMNS

        c_f, c_q, c_tau = COLUMNS["f_int"][0] + 2, COLUMNS["q"][0], COLUMNS["tau"][0]
        s = L[i0:i1, c_f]
        h = w.jerk_ticks
        sj = L[max(0, i0 - 2 * h) : i1, c_f]
        if sj.shape[0] > 2 * h:
            d2 = (sj[2 * h :] - 2.0 * sj[h:-h] + sj[: -2 * h]) / (h * self.dt) ** 2
        else:
            d2 = np.zeros(1)
        e = self.packed.q_d[i0:i1] - L[i0:i1, c_q : c_q + 2]
        tau = L[i0:i1, c_tau : c_tau + 2]
        terms = {
            "support": float(np.mean(s)) / w.force_scale,
            "jerk": float(np.sqrt(np.mean(d2 * d2))) / w.jerk_scale,
            "tracking": float(np.sqrt(np.mean(e * e))) / w.tracking_scale,
            "torque": float(np.sqrt(np.mean(tau * tau))) / w.torque_scale,
        }
        r = (
            w.support * terms["support"]
            - w.jerk * terms["jerk"]
            - w.tracking * terms["tracking"]
            - w.torque * terms["torque"]
        )
        return r, terms

    def finite(self, i0: int, i1: int) -> bool:
        return bool(np.all(np.isfinite(self.packed.L[i0:i1, :12])))


def _spaces(walks: _Walks) -> tuple[spaces.Box, spaces.Box]:
    p = walks.params
    lo, hi = _bounds(walks.base)
    if p.action == "delta":
        span = (hi - lo) / 10.0
        act = spaces.Box(low=-span, high=span, dtype=np.float64)
    else:
        act = spaces.Box(low=lo, high=hi, dtype=np.float64)
    obs = spaces.Box(low=-np.inf, high=np.inf, shape=(len(OBS_NAMES),), dtype=np.float64)
    return act, obs


class SRLWalkEnv(gym.Env[Array, Array]):
    """The SRL walking with its user; the policy sets the hip impedance (see the module)."""

    metadata: dict[str, Any] = {"render_modes": []}  # noqa: RUF012 (Gymnasium's class attribute)

    def __init__(self, params: EnvParams | None = None, **changes: Any) -> None:
        p = params or EnvParams()
        if changes:
            p = EnvParams.model_validate({**p.model_dump(), **changes})
        self.params = p
        self._walks = _Walks(p)
        act, obs = _spaces(self._walks)
        self.action_space: Any = act
        self.observation_space: Any = obs
        self._ep: _Episode | None = None

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Array, dict[str, Any]]:
        super().reset(seed=seed)
        self._ep = _Episode(self._walks, self.np_random, options or {})
        ep = self._ep
        ep.set_action(np.array([ep.K, ep.B]) if self.params.action == "absolute" else np.zeros(2),
                      self.params.action)  # fmt: skip
        return ep.observation(), self._info(ep, {})

    @staticmethod
    def _info(ep: _Episode, terms: dict[str, float]) -> dict[str, Any]:
        return {
            "recording": ep.recording,
            "speed": ep.speed,
            "t": ep.packed.done * ep.dt,
            "K": ep.K,
            "B": ep.B,
            **{f"reward_{k}": v for k, v in terms.items()},
        }

    def step(self, action: Array) -> tuple[Array, float, bool, bool, dict[str, Any]]:
        if self._ep is None:
            raise RuntimeError("call reset() before step()")
        ep = self._ep
        ep.set_action(action, self.params.action)
        from srlvic.sim import compiled

        i0 = ep.packed.done
        compiled.advance(ep.packed, self.params.ticks_per_step)
        i1 = ep.packed.done
        r, terms = ep.reward(i0, i1, self.params.reward)
        terminated = not ep.finite(i0, i1)
        if terminated or not math.isfinite(r):
            r, terminated = -10.0, True
        truncated = i1 >= ep.packed.n
        return ep.observation(), float(r), terminated, truncated, self._info(ep, terms)


class SRLWalkVectorEnv(VectorEnv[Array, Array, Array]):
    """``num_envs`` walks stepped together: one compiled call per step, parallel over cores
    (autoreset on the step after an episode ends, Gymnasium's default)."""

    metadata: dict[str, Any] = {  # noqa: RUF012 (Gymnasium's class attribute)
        "render_modes": [],
        "autoreset_mode": AutoresetMode.NEXT_STEP,
    }

    def __init__(self, num_envs: int = 2, params: EnvParams | None = None, **changes: Any):
        p = params or EnvParams()
        if changes:
            p = EnvParams.model_validate({**p.model_dump(), **changes})
        self.params = p
        self.num_envs = int(num_envs)
        self._walks = _Walks(p)
        act, obs = _spaces(self._walks)
        self.single_action_space, self.single_observation_space = act, obs
        self.action_space = gym.vector.utils.batch_space(act, self.num_envs)
        self.observation_space = gym.vector.utils.batch_space(obs, self.num_envs)
        self._eps: list[_Episode] = []
        self._rngs: list[np.random.Generator] = []
        self._ended = np.zeros(self.num_envs, dtype=bool)
        self._batch: Any = None

    def _rebatch(self) -> None:
        from srlvic.sim.compiled import Batch

        if self._batch is not None:
            self._batch.release()  # the ended episodes' runs: freed now, not by the collector
        self._batch = Batch([ep.packed for ep in self._eps])

    def reset(
        self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[Array, dict[str, Any]]:
        seeds = seed if isinstance(seed, list) else [
            None if seed is None else seed + j for j in range(self.num_envs)
        ]  # fmt: skip
        self._rngs = [np.random.default_rng(s) for s in seeds]
        self._eps = [_Episode(self._walks, g, options or {}) for g in self._rngs]
        for ep in self._eps:
            ep.set_action(np.array([ep.K, ep.B]), "absolute")
        self._ended[:] = False
        self._rebatch()
        return np.stack([ep.observation() for ep in self._eps]), {}

    def step(self, actions: Array) -> tuple[Array, Array, Array, Array, dict[str, Any]]:
        if not self._eps:
            raise RuntimeError("call reset() before step()")
        R = self.num_envs
        rew = np.zeros(R)
        term = np.zeros(R, dtype=bool)
        trunc = np.zeros(R, dtype=bool)
        restarted = False
        for j in np.flatnonzero(self._ended).tolist():  # autoreset on the step after the end
            self._eps[j] = _Episode(self._walks, self._rngs[j], {})
            self._eps[j].set_action(np.array([self._eps[j].K, self._eps[j].B]), "absolute")
            restarted = True
        if restarted:
            self._rebatch()
        i0 = np.array([ep.packed.done for ep in self._eps])
        for k, ep in enumerate(self._eps):
            if not self._ended[k]:
                ep.set_action(np.asarray(actions)[k], self.params.action)
        self._batch.advance(self.params.ticks_per_step)
        obs = []
        for k, ep in enumerate(self._eps):
            if self._ended[k]:
                obs.append(ep.observation())
                continue
            i1 = ep.packed.done
            r, _ = ep.reward(int(i0[k]), i1, self.params.reward)
            term[k] = not ep.finite(int(i0[k]), i1)
            if term[k] or not math.isfinite(r):
                r, term[k] = -10.0, True
            rew[k] = r
            trunc[k] = i1 >= ep.packed.n
            obs.append(ep.observation())
        was_ended = self._ended.copy()
        self._ended = (term | trunc) & ~was_ended
        return np.stack(obs), rew, term, trunc, {}


class RuleVICPolicy:
    """The paper's rule-based VIC as a policy: the level of the observed phase (SW, CM: low;
    ST: high), smoothed by the sigmoid schedule from the time the label changed (as the
    controller's own schedule, sampled at the steps)."""

    def __init__(self, env: SRLWalkEnv | SRLWalkVectorEnv) -> None:
        cfg = env._walks.base.controller
        self.levels = ((cfg.low.K, cfg.low.B), (cfg.low.K, cfg.low.B), (cfg.high.K, cfg.high.B))
        self.schedule = SigmoidSchedule(cfg.schedule, 2)
        self.mode = env.params.action
        self.reset()

    def reset(self) -> None:
        self.phase = 0
        self.schedule.reset(list(self.levels[0]), 0.0)
        self.current = np.array(self.levels[0], dtype=float)
        self.t = 0.0

    def __call__(self, obs: Array, dt: float) -> Array:
        """The action for observation ``obs``, ``dt`` [s] after the last one."""
        self.t += dt
        phase = int(np.argmax(obs[OBS_NAMES.index("phase_SW") : OBS_NAMES.index("phase_ST") + 1]))
        if phase != self.phase:
            self.schedule.retarget(list(self.current), list(self.levels[phase]), self.t)
            self.phase = phase
        s = self.schedule.fraction(self.t)
        start, target = self.schedule.start, self.schedule.target
        want = np.array([start[i] + s * (target[i] - start[i]) for i in range(2)])
        if self.mode == "delta":
            out = want - np.array([obs[OBS_NAMES.index("K")], obs[OBS_NAMES.index("B")]])
        else:
            out = want
        self.current = want
        return out


__all__ = [
    "OBS_NAMES",
    "EnvParams",
    "RewardWeights",
    "RuleVICPolicy",
    "SRLWalkEnv",
    "SRLWalkVectorEnv",
]
