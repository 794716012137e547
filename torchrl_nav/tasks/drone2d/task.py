"""drone2d: a planar quadrotor pops balloons (docs/papers/drone2d.md).

Scale (see envs_mjcf/drone2d.xml): the game's frame of 1/60 s is kept and
1 m = 29.358 px, which makes the game's gravity of 0.08 px/frame^2 equal to
9.81 m/s^2.  Hover thrust is m g / 2 per rotor, full thrust twice that, and the
pitch inertia is chosen so that a thrust difference turns the drone exactly as
the game's a'' = arm (Tr - Tl) / m does.  Rewards stay in the paper's units
(distances in pixels) so returns compare with its 950 and 1200.

Two modes: ``train`` (20-s episodes that end on a crash) and ``game`` (the 100-s
balloon game: a crash puts the drone out for 3 s, then it respawns at the start
at rest; the score is the number of balloons). The 3 s are rounded up to whole
5-frame steps, so the drone is out for at most 4 frames (67 ms) longer.  Balloon k of episode e of env i
is a fixed draw of (seed, i, e, k), so every agent faces the same sequence.

Observation (a cleaner equivalent of the paper's 7 values): balloon offset in
the world frame and in the body frame (/ 6.81 m), velocity (/ 5 m/s),
sin and cos of the pitch angle, pitch rate (/ 5 rad/s).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from torchrl_nav.envs.task import MujocoTask, load_mjcf
from torchrl_nav.errors import ConfigError
from torchrl_nav.schema import Choice, Float, Int, Key, non_negative, positive
from torchrl_nav.tasks.drone2d.rules import balloon_distance, frame_totals, observe

PAPER_HOVER = 0.04  # the paper's hover thrust per rotor, px/frame^2
_GRID = np.linspace(-1.0, 1.0, 5)
DISCRETE_SETS = {
    # the paper's five DQN actions as (a0, a1) of the thrust formula, with d = discrete_differential:
    # hover, up, down, two tilts
    "paper": np.array([[0.0, 0.0], [1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]),
    # (a0, a1) on a 5 x 5 grid of the continuous formula (d = differential): thrust and tilt in one
    # step, which the paper's set cannot do (the PID rounded to this grid scores as it does unrounded)
    "grid5": np.stack(np.meshgrid(_GRID, _GRID, indexing="ij"), -1).reshape(-1, 2),
}


@dataclass
class Drone2DParams:
    mode: str = "train"  # train | game
    episode_seconds: float = 20.0  # paper: 20-s training episodes
    game_seconds: float = 100.0  # paper: the 100-s balloon game
    respawn_seconds: float = 3.0  # paper: out for 3 s after a crash
    frame_skip: int = 5  # paper: each action held for 5 frames of 1/60 s
    differential: float = 0.003  # paper's d (hover = 0.04): 0.0006 (SAC run 2) or 0.003 (SAC_2)
    discrete_differential: float = 0.0006  # the DQN tilt actions (0.0406, 0.0394)
    discrete_set: str = "paper"  # the discrete actions: paper (5) or grid5 (25, see DISCRETE_SETS)
    gravity: float = 9.81  # m/s^2 (0.08 px/frame^2)
    px_per_m: float = 29.358  # the length scale, for the pixel-based reward
    hit_radius: float = 1.703  # 50 px
    crash_distance: float = 34.06  # 1000 px from the balloon
    balloon_half_extent: float = 6.81  # balloons uniform in [200, 600) px = +-200 px around the start
    reward: dict = field(
        default_factory=lambda: {
            "alive": 1.0 / 60.0,  # per frame alive
            "distance": -1.0 / (100 * 60),  # per frame per px of distance to the balloon
            "balloon": 100.0,  # per balloon
            "crash": -1000.0,  # on a crash (ends a training episode)
        }
    )
    # ranges beyond the field types (registry.task_params checks both before the task is built)
    limits: ClassVar[dict[str, Key]] = {
        **positive("episode_seconds", "game_seconds", "gravity", "px_per_m", "hit_radius", "crash_distance"),
        **non_negative("respawn_seconds", "balloon_half_extent"),
        "frame_skip": Int(ge=1),
        # d beyond hover (0.04) would ask one rotor for negative thrust
        "differential": Float(gt=0, le=0.04),
        "discrete_differential": Float(gt=0, le=0.04),
        "mode": Choice("train", "game"),
        "discrete_set": Choice("paper", "grid5"),
    }


class Drone2DTask(MujocoTask):
    name = "drone2d"
    params_cls = Drone2DParams
    obs_dim = 9
    action_dim = 2
    discrete_actions = DISCRETE_SETS["paper"]  # env.discrete_set picks the instance's
    forward_on_reset = False  # observations read qpos/qvel only
    stage_params = ("balloon_half_extent",)  # how far balloons appear (a curriculum can start them close)
    info_keys = {
        "reward/alive": float,
        "reward/distance": float,
        "reward/balloon": float,
        "reward/crash": float,
        "hits": int,
        "crashed": bool,
        "score": int,
        "out": bool,
    }

    def check_params(self, p: Drone2DParams) -> None:
        # (mode, frame_skip, discrete_set and every number are declared in Drone2DParams.limits)
        unknown = set(p.reward) - {"alive", "distance", "balloon", "crash"}
        if unknown:
            raise ConfigError("env.reward", sorted(unknown), "reward terms are alive, distance, balloon, crash")

    def __init__(
        self,
        params: Drone2DParams,
        num_envs: int,
        seed: int = 0,
        nthread: int = 0,
        env_offset: int = 0,
        action_mode: str = "continuous",
        mjcf: str = "drone2d.xml",
        env_ids: np.ndarray | None = None,
    ):
        self.check_params(params)
        self.discrete_actions = DISCRETE_SETS[params.discrete_set]
        model = load_mjcf(mjcf)
        model.opt.gravity[:] = (0.0, 0.0, -params.gravity)
        self.p = params
        self.frame_skip = params.frame_skip
        seconds = params.game_seconds if params.mode == "game" else params.episode_seconds
        self.frames_per_second = round(1.0 / model.opt.timestep)
        self.max_steps = int(round(seconds * self.frames_per_second / self.frame_skip))
        super().__init__(model, num_envs, seed, nthread, env_offset, action_mode, env_ids)
        mass = float(model.body("drone").mass[0])
        self.hover_force = mass * params.gravity / 2.0
        d = (
            params.discrete_differential
            if action_mode == "discrete" and params.discrete_set == "paper"
            else params.differential
        )
        self.diff_force = self.hover_force * d / PAPER_HOVER
        self.mocap_pos = self.batch.bind("mocap_pos")
        n = self.num_envs
        self.balloon = np.zeros((n, 2))
        self.extent = np.full(n, params.balloon_half_extent)  # each sim's balloon area, fixed per episode
        self.obs_scale = params.balloon_half_extent  # the observation's scale never changes
        self.score = np.zeros(n, np.int64)
        self.out_steps = np.zeros(n, np.int64)
        self.respawn_steps = int(np.ceil(params.respawn_seconds * self.frames_per_second / self.frame_skip))
        self._left_right = np.array([[1.0, -1.0]])
        self.rw = {k: float(params.reward.get(k, 0.0)) for k in ("alive", "distance", "balloon", "crash")}

    # ---- hooks -----------------------------------------------------------
    def _new_balloons(self, ids: np.ndarray) -> None:
        h = self.extent[ids, None]
        self.balloon[ids] = (self.streams.uniform("balloon", ids, 2) * 2.0 - 1.0) * h
        self.mocap_pos[ids, 0, 0] = self.balloon[ids, 0]
        self.mocap_pos[ids, 0, 2] = self.balloon[ids, 1]

    def _reset_sims(self, ids: np.ndarray) -> None:
        self.streams.restart("balloon", ids, self.episodes[ids])
        self.extent[ids] = self.p.balloon_half_extent
        self.score[ids] = 0
        self.out_steps[ids] = 0
        self._new_balloons(ids)  # the drone starts at the origin, at rest (MuJoCo's reset state)

    def discrete_as_continuous(self, trained: Drone2DParams | None = None) -> np.ndarray:
        # the same thrusts: the paper's tilts differ by discrete_differential, the grid's by differential,
        # and this task's continuous a1 by its differential (a ratio above 1 is clipped when played)
        p = trained or self.p
        d = p.discrete_differential if p.discrete_set == "paper" else p.differential
        return DISCRETE_SETS[p.discrete_set] * np.array([1.0, d / self.p.differential])

    def thrusts(self, action: np.ndarray) -> np.ndarray:
        """The paper's thrust formula: T = hover (1 + a0) +- d a1, left then right, in N."""
        common = self.hover_force * (1.0 + action[:, :1])
        return common + self.diff_force * action[:, 1:] * self._left_right

    def _simulate(self, action: np.ndarray):
        """Hold the thrusts for frame_skip frames and score every frame, as the game does.

        Physics runs in one C call that records the pose after each frame; the
        game rules then look at every frame at once (balloons never affect the
        dynamics, so they can be scored after the fact).
        """
        self.ctrl[:] = self.thrusts(action)
        traj = self.physics_rollout(self.frame_skip)  # (n, F, nq): x, z, pitch after each frame
        px, pz = traj[:, :, 0], traj[:, :, 1]
        in_game = self.out_steps == 0
        n = self.num_envs
        dist, hit_at, start = np.empty((n, self.frame_skip)), np.empty(n, np.int64), np.zeros(n, np.int64)
        hits = np.zeros(n, np.int64)
        while True:  # one pass per balloon reached within this step (rarely more than one)
            balloon_distance(px, pz, self.balloon, in_game, start, self.p.hit_radius, dist, hit_at)
            ids = np.flatnonzero(hit_at >= 0)
            if not len(ids):
                break
            hits[ids] += 1
            self._new_balloons(ids)
            start[:] = -1
            start[ids] = hit_at[ids] + 1  # frames after the hit are scored against the new balloon
        crashed, alive_frames, dist_sum = np.empty(n, bool), np.empty(n, np.int64), np.empty(n)
        frame_totals(dist, in_game, self.p.crash_distance, crashed, alive_frames, dist_sum)
        self._after_crash(crashed, ~in_game)
        self.score += hits
        terms = {
            "alive": self.rw["alive"] * alive_frames,
            "distance": self.rw["distance"] * self.p.px_per_m * dist_sum,
            "balloon": self.rw["balloon"] * hits,
            "crash": self.rw["crash"] * crashed,
        }
        reward = terms["alive"] + terms["distance"] + terms["balloon"] + terms["crash"]
        terminated = crashed if self.p.mode == "train" else np.zeros(self.num_envs, bool)
        info = {f"reward/{k}": v for k, v in terms.items()}
        # out: the drone spent this step out of the game (or crashed in it), as the reward shows
        info.update(hits=hits, crashed=crashed, score=self.score.copy(), out=~in_game | crashed)
        return reward, terminated, info

    def _after_crash(self, crashed: np.ndarray, was_out: np.ndarray) -> None:
        """Game mode: a crashed drone is out for respawn_seconds (rounded up to whole steps),
        held at the start, then flies again from rest."""
        if self.p.mode != "game":
            return
        self.out_steps = np.maximum(self.out_steps - 1, 0)
        self.out_steps[crashed] = self.respawn_steps
        held = crashed | was_out  # every step spent out ends at the start, at rest
        self.qpos[held] = 0.0
        self.qvel[held] = 0.0

    def _observe(self) -> np.ndarray:
        obs = np.empty((self.num_envs, self.obs_dim), np.float32)  # fresh: tensors made from it share it
        observe(self.qpos, self.qvel, self.balloon, self.obs_scale, obs)
        return obs

    # ---- policy.json -------------------------------------------------------
    def observation_fields(self) -> list[dict]:
        scale = f"/ {self.obs_scale} m (the balloon area's half extent)"
        return [
            {"name": "balloon_offset_world", "size": 2, "unit": "m", "scaling": f"(dx, dz) world frame {scale}"},
            {"name": "balloon_offset_body", "size": 2, "unit": "m", "scaling": f"(dx, dz) body frame {scale}"},
            {"name": "velocity", "size": 2, "unit": "m/s", "scaling": "(vx, vz) world frame / 5"},
            {"name": "pitch_sin", "size": 1, "unit": "", "scaling": "sin of the pitch angle"},
            {"name": "pitch_cos", "size": 1, "unit": "", "scaling": "cos of the pitch angle"},
            {"name": "pitch_rate", "size": 1, "unit": "rad/s", "scaling": "/ 5"},
        ]

    def command_layout(self) -> dict:
        return {
            "command": "thrusts",
            "command_names": ["left_N", "right_N"],
            "hover_force_N": float(self.hover_force),
            "diff_force_N": float(self.diff_force),
            "mapping": "left = hover (1 + a0) + diff a1 * side_left, right = hover (1 + a0) + diff a1 * side_right",
            "sides": [float(x) for x in np.ravel(self._left_right)],
        }

    # ---- evaluation --------------------------------------------------------
    eval_params = {"mode": "game"}
    headline_metric = "balloons_per_100s"

    def episode_metrics(self, info):
        out = super().episode_metrics(info)
        out["balloons_per_100s"] = info["score"] * (100.0 / self.p.game_seconds)
        return out

    # ---- scene -----------------------------------------------------------
    def scene_state(self) -> dict[str, np.ndarray]:
        """World-frame state for the Rerun scene recorder and the viewer."""
        return {
            "drone_pos": self.qpos[:, :2].copy(),
            "drone_angle": self.qpos[:, 2].copy(),
            "thrust": np.asarray(self.ctrl).copy(),
            "balloon_pos": self.balloon.copy(),
            "score": self.score.copy(),
            "out": self.out_steps > 0,
        }

    @classmethod
    def scene_blueprint(cls):
        from torchrl_nav.tasks.drone2d.scene import drone2d_blueprint

        return drone2d_blueprint()

    def log_scene(self, recorder, rows, agents=None) -> None:
        from torchrl_nav.tasks.drone2d.scene import (
            log_drone2d_scene,  # rerun only when recording
        )

        state = {k: v[rows] for k, v in self.scene_state().items()}
        state["episode"] = self.episodes[rows]
        log_drone2d_scene(recorder, state, agents)
