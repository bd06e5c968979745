"""Reading a `jax.profiler` trace: GPU time per kernel, and per part of a training iteration.

Kernels are attributed to parts through the compiled program's HLO: a GPU kernel event names
its HLO instruction (`args["hlo_op"]`, or the kernel name itself for XLA's fusions), the HLO
text gives that instruction's `op_name`, and the innermost named scope in it
(`fac_jax.train.iteration` and `fac_jax.agent.update` open them) is the part. Scopes under a
gradient (`transpose(jvp(...))`) count as the backward pass. Warp's kernels (physics and the
batch renderer) are told apart by their names.
"""

from __future__ import annotations

import glob
import gzip
import json
import os
import re

# Warp kernels are named `<function>_<hash>_cuda_kernel_forward`; the batch renderer's are the
# ray-casting ones. Everything else on the GPU is XLA's (network updates, replay, glue).
RENDER_WORDS = ("render", "ray", "bvh", "pixel", "image", "camera", "light", "shade")

# named scope -> part of an iteration; the innermost scope of an op's name decides
SCOPES = {"encoder": "encoder", "augment": "replay_gather_augment",
          "sample": "replay_gather_augment", "critic": "mlp", "actor": "mlp",
          "target": "optimizer", "optimizer": "optimizer", "priors": "priors",
          "act": "acting", "env": "env_xla", "reward": "reward", "store": "replay_write",
          "learn": "learn_other"}

_INSTR = re.compile(r'^\s*(?:ROOT\s+)?%?([\w.\-]+)\s*=.*?metadata=\{[^}]*op_name="([^"]*)"')


def kernel_category(name: str) -> str:
    low = name.lower()
    if "cuda_kernel" in low or low.startswith("wp_"):
        return "render" if any(w in low for w in RENDER_WORDS) else "sim"
    if "memcpy" in low or "memset" in low:
        return "memcpy"
    return "xla"


def hlo_op_names(hlo_text: str) -> dict[str, str]:
    """HLO instruction name -> its op_name metadata, from a compiled program's `as_text()`;
    each name also under its kernel spelling ('.' and '-' as '_')."""
    out = {}
    for line in hlo_text.splitlines():
        m = _INSTR.match(line)
        if m:
            out[m.group(1)] = m.group(2)
            out.setdefault(re.sub(r"[.\-]", "_", m.group(1)), m.group(2))
    return out


def scope_part(op_name: str) -> str | None:
    """The part of an iteration an op belongs to (its innermost known named scope, with
    `_backward` for the encoder under a gradient); None if it is in none."""
    for seg in reversed(op_name.split("/")):
        base = re.sub(r"^(?:\w+\()+|\)+$", "", seg)
        if base in SCOPES:
            part = SCOPES[base]
            if part == "encoder":
                return "encoder_backward" if "transpose(" in seg else "encoder_forward"
            return part
    return None


def _part(e: dict, ops: dict[str, str]) -> str:
    cat = kernel_category(e["name"])
    if cat in ("sim", "render", "memcpy"):
        return cat
    args = e.get("args") or {}
    op = args.get("tf_op") or args.get("long_name") or ""
    if not scope_part(op):
        op = ops.get(str(args.get("hlo_op", "")), "") or ops.get(e["name"], "") or op
    return scope_part(op) or "xla_other"


def summarize_trace(trace_dir: str, wall_s: float, top: int = 30,
                    hlo_text: str | None = None) -> dict:
    """GPU time per kernel category from a `jax.profiler` perfetto trace: where the time of a
    traced run goes (sim, render, XLA), how busy the GPU was over `wall_s`, and with the traced
    program's `hlo_text`, the split by part of an iteration (`s_by_part`, `fraction_by_part`,
    `attributed_fraction`: the share of XLA kernel time matched to an HLO op)."""
    paths = glob.glob(f"{trace_dir}/**/*trace.json.gz", recursive=True)
    if not paths:
        return {"error": f"no trace under {trace_dir}"}
    with gzip.open(max(paths, key=os.path.getmtime)) as f:  # this run's, not an older one
        events = json.load(f)["traceEvents"]
    procs = {e["pid"]: e["args"].get("name", "") for e in events
             if e.get("ph") == "M" and e.get("name") == "process_name"}
    gpu = {pid for pid, n in procs.items() if "gpu" in n.lower() or "/device:" in n.lower()}
    kernels = [e for e in events if e.get("ph") == "X" and e.get("pid") in gpu and "dur" in e]
    ops = hlo_op_names(hlo_text) if hlo_text else {}
    by_kernel: dict[str, float] = {}
    cats: dict[str, float] = {}
    parts: dict[str, float] = {}
    for e in kernels:
        t = e["dur"] * 1e-6
        by_kernel[e["name"]] = by_kernel.get(e["name"], 0.0) + t
        cats[kernel_category(e["name"])] = cats.get(kernel_category(e["name"]), 0.0) + t
        p = _part(e, ops)
        parts[p] = parts.get(p, 0.0) + t
    busy = _union_s([(e["ts"], e["ts"] + e["dur"]) for e in kernels])
    total = sum(cats.values()) or 1.0
    out = {"gpu_busy_s": busy, "wall_s": wall_s, "busy_fraction": busy / wall_s,
           "host_gap_s": max(wall_s - busy, 0.0),
           "kernel_s_by_category": cats,
           "fraction_by_category": {k: v / total for k, v in cats.items()},
           "kernels": len(by_kernel), "launches": len(kernels),
           "top_kernels": sorted(([n[:120], round(t, 4), kernel_category(n)]
                                  for n, t in by_kernel.items()), key=lambda x: -x[1])[:top],
           "event_arg_keys": sorted({k for e in kernels[:200] for k in (e.get("args") or {})})}
    if hlo_text:
        xla = cats.get("xla", 0.0) or 1.0
        out |= {"s_by_part": parts, "fraction_by_part": {k: v / total for k, v in parts.items()},
                "attributed_fraction": 1.0 - parts.get("xla_other", 0.0) / xla}
    return out


def _union_s(spans: list[tuple[float, float]]) -> float:
    """Seconds covered by the union of [start, end) spans in microseconds (streams overlap)."""
    busy, end = 0.0, -1.0
    for a, b in sorted(spans):
        if b > end:
            busy += (b - max(a, end)) * 1e-6
            end = b
    return busy
