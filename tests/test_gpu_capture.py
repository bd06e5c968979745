"""`fac sweep`'s CUDA graph capture settings on a GPU (`fac_jax.gpu_capture`), checked without
one: which XLA flag and Warp graph mode the GPU path sets, that a user's own settings are kept,
that nothing changes off a GPU, and that MJX's Warp calls get the mode."""

import mujoco
import pytest

from fac_jax import cli, gpu_capture
from mjx_envs.base import MjxPhysics, warp_graph_mode

FIX = {"XLA_FLAGS": "--xla_gpu_enable_command_buffer=", "FAC_WARP_GRAPH_MODE": "NONE"}


def test_the_gpu_path_turns_off_xla_command_buffers_and_warp_graphs_when_asked():
    on = {"FAC_GPU_CAPTURE_FIX": "1"}
    assert gpu_capture.capture_env(on) == FIX
    # appended to the user's flags, never replacing them
    assert gpu_capture.capture_env(on | {"XLA_FLAGS": "--xla_gpu_autotune_level=4"})[
        "XLA_FLAGS"] == "--xla_gpu_autotune_level=4 --xla_gpu_enable_command_buffer="
    own = {"XLA_FLAGS": "--xla_gpu_enable_command_buffer=FUSION", "FAC_WARP_GRAPH_MODE": "WARP"}
    assert gpu_capture.capture_env(on | own) == {}  # the user's own choices stay
    assert gpu_capture.capture_env({}) == {}  # off unless asked: unproven and untimed
    assert gpu_capture.capture_env({"FAC_GPU_CAPTURE_FIX": "0"}) == {}
    env = on | {"XLA_FLAGS": "--x"}
    assert gpu_capture.apply(env, cuda=True) == {**FIX, "XLA_FLAGS": "--x " + FIX["XLA_FLAGS"]}
    assert env == on | {**FIX, "XLA_FLAGS": "--x " + FIX["XLA_FLAGS"]}


def test_nothing_changes_off_a_gpu():
    env = {"XLA_FLAGS": "--x"}
    assert gpu_capture.apply(env, cuda=False) == {} and env == {"XLA_FLAGS": "--x"}
    env = {"JAX_PLATFORMS": "cpu"}
    assert gpu_capture.apply(env, cuda=True) == {} and env == {"JAX_PLATFORMS": "cpu"}


def test_fac_sweep_applies_the_settings_before_anything_else(monkeypatch):
    calls = []
    monkeypatch.setattr(gpu_capture, "apply", lambda: calls.append(True) or {})
    assert cli.main(["sweep", "no-such-grid"]) == 2  # even a bad grid: applied first
    assert calls == [True]


def test_mjx_warp_calls_take_the_graph_mode(monkeypatch):
    import warp

    m = mujoco.MjModel.from_xml_string(
        "<mujoco><worldbody><body><freejoint/><geom size='.1'/></body></worldbody></mujoco>")
    monkeypatch.setenv("FAC_WARP_GRAPH_MODE", "NONE")
    assert warp_graph_mode("jax") is None
    phys = MjxPhysics(m, "warp", naconmax=4, njmax=16)
    assert phys.mx.opt._impl.graph_mode == warp.JaxCallableGraphMode.NONE
    monkeypatch.setenv("FAC_WARP_GRAPH_MODE", "GRAPH")
    with pytest.raises(ValueError, match="FAC_WARP_GRAPH_MODE='GRAPH'"):
        warp_graph_mode("warp")
    monkeypatch.delenv("FAC_WARP_GRAPH_MODE")
    assert warp_graph_mode("warp") is None
