"""fac_jax.trace: GPU kernels of a profile attributed to parts of an iteration via the HLO."""

import gzip
import json

import jax

from fac_jax.agent import HParams, Networks, update
from fac_jax.trace import hlo_op_names, scope_part, summarize_trace
from mjx_envs.names import ACTION_SIZE

from tests.test_update import CFG, _batch


def test_scope_part_takes_the_innermost_scope_and_the_backward_pass():
    assert scope_part("jit(run)/while/body/learn/sample/gather") == "replay_gather_augment"
    assert scope_part("jit(run)/learn/while/body/jvp(encoder)/conv") == "encoder_forward"
    assert scope_part("jit(run)/learn/transpose(jvp(encoder))/conv") == "encoder_backward"
    assert scope_part("jit(run)/act/priors/dot_general") == "priors"
    assert scope_part("jit(run)/reward/add") == "reward"
    assert scope_part("jit(run)/while/add") is None


def _update_hlo():
    hp = HParams.from_config(CFG)
    batch, succ = _batch(jax.random.key(1))
    nets = Networks(CFG, pixels=True, action_dim=ACTION_SIZE)
    agent = nets.init(jax.random.key(0), batch["obs"][0], hp)
    f = jax.jit(lambda ag, bt, sc, k: update(nets, ag, hp, bt, sc, k, 0.2, 1.0))
    return f.lower(agent, batch, succ, jax.random.key(2)).compile().as_text()


def test_the_update_hlo_names_every_part_and_a_trace_is_split_by_them(tmp_path):
    hlo = _update_hlo()
    ops = hlo_op_names(hlo)
    parts = {scope_part(v) for v in ops.values()}
    assert {"encoder_forward", "encoder_backward", "mlp", "optimizer",
            "replay_gather_augment"} <= parts
    fwd = next(k for k, v in ops.items() if scope_part(v) == "encoder_forward")
    opt = next(k for k, v in ops.items() if scope_part(v) == "optimizer")
    gpu = 7
    events = [{"ph": "M", "name": "process_name", "pid": gpu, "args": {"name": "/device:GPU:0"}},
              {"ph": "M", "name": "process_name", "pid": 1, "args": {"name": "/host:CPU"}},
              {"ph": "X", "pid": gpu, "name": "some_kernel", "ts": 0, "dur": 300,
               "args": {"hlo_op": fwd}},
              {"ph": "X", "pid": gpu, "name": opt.replace(".", "_"), "ts": 300, "dur": 100},
              {"ph": "X", "pid": gpu, "name": "render_megakernel_ab_cuda_kernel_forward",
               "ts": 400, "dur": 200},
              {"ph": "X", "pid": gpu, "name": "unknown_fusion", "ts": 500, "dur": 400},
              {"ph": "X", "pid": 1, "name": "host_op", "ts": 0, "dur": 5000}]
    d = tmp_path / "plugins" / "profile" / "x"
    d.mkdir(parents=True)
    with gzip.open(d / "host.trace.json.gz", "wt") as f:
        json.dump({"traceEvents": events}, f)
    out = summarize_trace(str(tmp_path), wall_s=0.002, hlo_text=hlo)
    s = {k: round(v * 1e6) for k, v in out["s_by_part"].items()}
    assert s == {"encoder_forward": 300, "optimizer": 100, "render": 200, "xla_other": 400}
    assert abs(out["gpu_busy_s"] - 900e-6) < 1e-9  # the render overlaps the last kernel
    assert abs(out["host_gap_s"] - 1100e-6) < 1e-9
    assert abs(out["attributed_fraction"] - 0.5) < 1e-9  # 400 of 800 us of XLA kernels
