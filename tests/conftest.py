import functools
import os
import tempfile

# One persistent XLA compilation cache for every test process (xdist workers, and the sweep
# tests' subprocesses through the environment): a program rebuilt with the same shapes (a
# resumed run, a restarted sweep) compiles once. Keyed by jax version, flags and HLO.
os.environ.setdefault("JAX_COMPILATION_CACHE_DIR",
                      os.path.join(tempfile.gettempdir(), "fac-jax-test-xla-cache"))
# a size bound turns on eviction, and with it the file lock that keeps one process from
# reading an entry another is still writing
os.environ.setdefault("JAX_COMPILATION_CACHE_MAX_SIZE", str(4 << 30))

import jax  # noqa: E402  (after the cache setting, which jax reads at import)
import pytest

import mjx_envs


@functools.cache
def compiled(task: str):
    """One jitted (env, reset, step) per task, shared by every test of the process (CPU compiles
    are slow)."""
    env = mjx_envs.make(task)  # the default backend (`mjx_envs.default_impl`: the C engine on a CPU)
    return env, jax.jit(env.reset), jax.jit(env.step)


@pytest.fixture(params=mjx_envs.TASKS)
def task(request):
    return request.param
