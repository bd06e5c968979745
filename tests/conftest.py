import functools

import jax
import pytest

import mjx_envs


@functools.cache
def compiled(task: str):
    """One jitted (env, reset, step) per task, shared by the whole session (CPU compiles are slow)."""
    env = mjx_envs.make(task)  # the default backend (Warp here: compiles in seconds)
    return env, jax.jit(env.reset), jax.jit(env.step)


@pytest.fixture(params=mjx_envs.TASKS)
def task(request):
    return request.param
