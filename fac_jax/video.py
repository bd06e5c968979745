"""A watchable evaluation video: a few episodes of the actor's mean action, drawn at
`size` x `size` by a render context of their own (the 84x84 training render is untouched),
tiled side by side, each tile framed green from the step its episode first succeeds."""

from __future__ import annotations

import math
import warnings

import jax
import jax.numpy as jnp
import numpy as np

from fac_jax.config import TrainConfig

BORDER = 4  # pixels of the success frame
GREEN = np.array([40, 200, 60], np.uint8)


def encoder_available() -> bool:
    """MP4 needs imageio's ffmpeg plugin (`pip install imageio-ffmpeg`)."""
    try:
        import imageio_ffmpeg  # noqa: F401
    except ImportError:
        return False
    return True


def rollout_frames(cfg: TrainConfig, agent, size: int = 256, episodes: int = 4,
                   seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """-> (frames uint8 [T, episodes, size, size, 3], success so far [T, episodes]) of
    `episodes` evaluation episodes from random resets."""
    import mjx_envs
    from fac_jax.agent import Networks
    from mjx_envs.pixels import Renderer

    env = mjx_envs.make_vec(cfg.task, episodes, obs_type=cfg.obs_type,
                            action_repeat=cfg.action_repeat,
                            frame_stack=cfg.frame_stack, impl=cfg.impl)
    camera = Renderer(env.task_env, episodes, size=size)
    nets = Networks(cfg.agent, cfg.obs_type == "pixels", env.action_size)
    steps = env.episode_steps

    def body(c, _):
        s, won = c
        frame = camera.render_batch(s.data)  # before the step: the last one auto-resets
        s = env.step(s, nets.mean_action(agent, s.obs))
        return (s, jnp.maximum(won, s.metrics["success"])), (frame, won)

    s0 = env.reset(jax.random.key(seed))
    _, (frames, won) = jax.jit(lambda s: jax.lax.scan(
        body, (s, jnp.zeros(episodes)), None, length=steps))(s0)
    return np.asarray(frames), np.asarray(won)


def tile(frames: np.ndarray, won: np.ndarray) -> np.ndarray:
    """[T, E, H, W, 3] frames, [T, E] success -> [T, rows*H, cols*W, 3], successful episodes
    framed green."""
    t, e, h, w, _ = frames.shape
    frames = frames.copy()
    edge = np.zeros((h, w), bool)
    edge[:BORDER], edge[-BORDER:], edge[:, :BORDER], edge[:, -BORDER:] = True, True, True, True
    mask = (won > 0)[:, :, None, None] & edge[None, None]
    frames[mask] = GREEN
    cols = math.ceil(math.sqrt(e))
    rows = math.ceil(e / cols)
    grid = np.zeros((t, rows * h, cols * w, 3), np.uint8)
    for i in range(e):
        r, c = divmod(i, cols)
        grid[:, r * h:(r + 1) * h, c * w:(c + 1) * w] = frames[:, i]
    return grid


def write_eval_video(cfg: TrainConfig, agent, stem: str, size: int = 256,
                     episodes: int = 4) -> str:
    """Writes STEM.mp4 (or STEM.gif without an MP4 encoder); returns the path."""
    import imageio

    if size < 16 or episodes < 1:
        raise ValueError(f"video size must be >= 16 and episodes >= 1, got {size}, {episodes}")
    frames, won = rollout_frames(cfg, agent, size, episodes, seed=cfg.seed + 2)
    grid = tile(frames, won)
    fps = 20
    if encoder_available():
        path = stem + ".mp4"
        with warnings.catch_warnings():  # ffmpeg is a subprocess: its fork execs at once
            warnings.filterwarnings("ignore", "os.fork", RuntimeWarning)
            imageio.mimsave(path, list(grid), fps=fps, macro_block_size=1)
    else:
        path = stem + ".gif"
        imageio.mimsave(path, list(grid), duration=1000 / fps, loop=0)
    return path
