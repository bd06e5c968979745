"""FAC configuration: frozen dataclasses. Defaults are the paper's where it gives one (lambda,
frames, seed frames, frame stack, action repeat, feature_dim, the std's ends), DrQ-v2's where it
defers to DrQ-v2 (App., "Experimental Details of FAC": lr, batch, n-step, gamma, tau, hidden, std clip, the std schedule's
length, one update per 2 agent steps), ours elsewhere (alpha, beta, sigma-hat, 16 envs, state
observations, the scripted priors): docs/design.md, "Where each default comes from"."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

from mjx_envs.names import ACTION_REPEAT, DEFAULT_TASK, FRAME_STACK

# which ended episodes enter the success buffer (AgentConfig.success_buffer_rule)
SUCCESS_RULES = ("any_step", "final_step")


@dataclass(frozen=True)
class PriorConfig:
    """Priors by name (see `priors`): e.g. policy="expert+discretize+uniform(0.2)"."""

    policy: str = "expert"
    value: str = "oracle"
    success: str = "ground_truth"


@dataclass(frozen=True)
class AgentConfig:
    """DrQ-v2 backbone plus FAC's terms. Float fields are also `HParams` (vmappable)."""

    lr: float = 1e-4
    batch_size: int = 256
    nstep: int = 3
    gamma: float = 0.99
    tau: float = 0.01
    feature_dim: int = 50
    hidden_dim: int = 1024
    std_init: float = 1.0
    std_final: float = 0.1
    std_steps: int = 100_000  # agent steps of the linear schedule (DrQ-v2 `linear(1,.1,100000)`)
    std_clip: float = 0.3  # clip of the update's action noise (acting noise is unclipped)
    # clip the behaviour noise at std_clip too: not DrQ-v2's `act` (it samples with
    # clip=None); how this code acted before 45393b9, kept to reproduce those results
    clip_behaviour_noise: bool = False
    constant_std: float | None = None  # real-robot option: 0.1
    # std of the TD target's action noise (clipped at std_clip); None: the exploration std,
    # as DrQ-v2. Not the paper's setting; 0 or 0.1 does not stop FAC's collapses after
    # success (docs/results.md, "What holds it")
    target_std: float | None = None
    # LayerNorm in every actor and critic MLP layer: the paper's real-robot setting, ours by
    # default (runs fall back after success less often: README, "FAC after success"); the
    # DrQ-v2 methods (fac_jax.methods) keep DrQ-v2's MLPs without it
    layernorm_mlp: bool = True
    lam: float = 100.0  # lambda on the success reward
    alpha: float = 1.0  # weight of L_succ (success-buffer imitation)
    beta: float = 1.0  # weight of L_reg (KL to the policy prior)
    # sigma-hat of the Gaussians N(M_pi(s), sigma-hat^2) and N(a, sigma-hat^2) that L_reg and
    # L_succ pull the actor towards; 0: the actor's own scheduled std
    kl_std: float = 0.0
    reward: str = "fac"  # "fac": lam*M_R + gamma*M_V(s') - M_V(s); "env": dense reward; "success": M_R
    use_success_buffer: bool = True
    # which ended episodes enter the success buffer: "any_step" (M_R flagged any of its steps,
    # the paper's "successful trajectories identified by M_R") or "final_step" (its last step)
    success_buffer_rule: str = "any_step"
    q_filter: bool = False  # real-robot option: act with the prior when its min-Q is larger
    utd: float = 0.5  # gradient updates per agent step (DrQ-v2 updates every 2nd step)
    pretrain_demos: int = 0  # drqv2-warmup: BC the actor on this many successful prior episodes
    pretrain_rounds: int = 2  # prior episodes collected for it: rounds x num_envs
    pretrain_steps: int = 1000
    # conv encoder compute dtype; parameters and optimizer stay float32. "bfloat16" is a
    # speed option for GPUs (tensor cores), not the paper's setting
    encoder_dtype: str = "float32"
    # how the encoder's convolutions run on a GPU (ENCODER_CONVS; the same numbers up to float
    # rounding, `fac_jax.conv.GPU_FORMS`): "autodiff" (cuDNN's forward and gradient kernels),
    # "s2d" (the strided first layer as a stride-1 convolution on 2x2 pixel blocks), "patches"
    # (its filter gradient as one matrix product); the CPU runs its own form whatever this says,
    # except for "im2col" (every convolution as patches x filters, on every platform: vmapped
    # runs' convolutions become one batched matrix product instead of a grouped convolution)
    encoder_conv: str = "autodiff"
    # the networks' initialisation (INITS): "drqv2" as DrQ-v2's `utils.weight_init`
    # (orthogonal, gain 1, on every Linear; gain sqrt(2) on convs; zero biases); "relu_gain":
    # hidden Linears at gain sqrt(2) and the trunk's Linear lecun-normal (results measured
    # with it and the two side by side: docs/results.md, "The networks' initialisation")
    init: str = "drqv2"


INITS = ("drqv2", "relu_gain")
ENCODER_CONVS = ("autodiff", "s2d", "patches", "im2col")


@dataclass(frozen=True)
class RunConfig:
    """What every trainer's run states (FAC's `TrainConfig`, Brax's `BraxConfig` inherit it):
    the task, the physics backend (None: `mjx_envs.default_impl()`), the action repeat, the
    frame budget (100k frames: DrQ-v2's and the paper's) and the evaluation schedule, the
    seed."""
    task: str = DEFAULT_TASK
    impl: str | None = None
    action_repeat: int = ACTION_REPEAT
    frames: int = 100_000  # env steps (agent steps x action repeat)
    eval_every_frames: int = 10_000
    eval_episodes: int = 10
    seed: int = 1


@dataclass(frozen=True)
class TrainConfig(RunConfig):
    """A run of FAC or a method that trains as FAC does (`fac_jax.methods`): a RunConfig and
    its observations, envs, buffers, agent and priors."""
    obs_type: str = "state"
    num_envs: int = 16
    frame_stack: int = FRAME_STACK
    seed_frames: int = 4000
    # real-robot option: the prior acts the first N episodes, counted over all envs (the
    # paper's real-robot warm-up: its first 10 trajectories)
    warmup_prior_episodes: int = 0
    replay_size: int = 1_000_000  # transitions, split evenly over envs
    success_buffer_episodes: int = 256
    agent: AgentConfig = field(default_factory=AgentConfig)
    prior: PriorConfig = field(default_factory=PriorConfig)


# FAC's config presets (`fac train --preset NAME`); other methods' defaults: fac_jax.methods
PRESETS: dict[str, dict] = {
    "fac": {},
    "no-policy-prior": {"prior.policy": "none"},
    "no-value-prior": {"prior.value": "none"},
    "no-success-prior": {"prior.success": "none"},
    "no-success-buffer": {"agent.use_success_buffer": False},
    "real-robot": {"agent.utd": 20.0, "agent.layernorm_mlp": True, "agent.q_filter": True,
                   "agent.constant_std": 0.1, "agent.feature_dim": 512, "frame_stack": 1,
                   "action_repeat": 1, "warmup_prior_episodes": 10},
}


def replace_path(cfg, path: str, value):
    """cfg with the dotted field `path` ("agent.lam") set to value."""
    head, _, rest = path.partition(".")
    fields = {f.name: f for f in dataclasses.fields(cfg)}
    if head not in fields:
        now = f"; it is now {RENAMED[head]!r}" if head in RENAMED and head == path else ""
        raise ValueError(f"unknown config field {path!r}{now}")
    if rest:
        try:
            inner = replace_path(getattr(cfg, head), rest, value)
        except ValueError as e:  # name the whole path
            raise ValueError(str(e).replace(rest, path, 1)) from None
        return dataclasses.replace(cfg, **{head: inner})
    return dataclasses.replace(cfg, **{head: _typed(path, str(fields[head].type), value)})


def replace_paths(cfg, overrides: dict):
    """cfg with every dotted field of `overrides` ({"agent.lam": 10, ...}) set, in order."""
    for path, value in overrides.items():
        cfg = replace_path(cfg, path, value)
    return cfg


def parse_sets(items: list[str]) -> dict:
    """["agent.lam=10", "obs_type=pixels"] -> {"agent.lam": 10, "obs_type": "pixels"}: each value
    read as JSON where it parses (numbers, booleans, null), else kept as a string."""
    out = {}
    for item in items:
        path, eq, value = item.partition("=")
        if not eq or not path:
            raise ValueError(f"--set takes PATH=VALUE (e.g. agent.lam=10), got {item!r}")
        try:
            out[path] = json.loads(value)
        except json.JSONDecodeError:
            out[path] = value
    return out


def _typed(path: str, kind: str, value):
    """value checked against the field's annotation ("float", "int | None", ...): ints pass as
    floats, anything else of the wrong kind is an error naming the field."""
    want = {"float": (float, int), "int": (int,), "bool": (bool,), "str": (str,)}
    types = [t.strip() for t in kind.split("|")]
    if value is None and "None" in types:
        return value
    for t in types:
        ok = want.get(t)
        if ok is None:  # an annotation this check does not know: leave it to validation
            return value
        if isinstance(value, ok) and not (t != "bool" and isinstance(value, bool)):
            return float(value) if t == "float" else value
    raise ValueError(f"{path} must be {kind}, got {value!r}")


def preset(name: str, cfg: TrainConfig | None = None) -> TrainConfig:
    if name not in PRESETS:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(PRESETS)}")
    return replace_paths(TrainConfig() if cfg is None else cfg, PRESETS[name])


def _at_least_one(cfg, names) -> None:
    for name in names:
        if getattr(cfg, name) < 1:
            raise ValueError(f"{name} must be >= 1, got {getattr(cfg, name)}")


def validate_run(cfg: RunConfig, obs_type: str) -> None:
    """The checks of a RunConfig's fields: the task, the backend for `obs_type`, the sizes."""
    from mjx_envs.names import check_choice

    check_choice(cfg.task, obs_type, cfg.impl)
    _at_least_one(cfg, ("action_repeat", "frames", "eval_every_frames", "eval_episodes"))


def validate(cfg: TrainConfig) -> None:
    """Every check of the config's own fields (prior specs are checked by building them:
    `resolve`), before anything is built or compiled."""
    validate_run(cfg, cfg.obs_type)
    a = cfg.agent
    if a.reward not in ("fac", "env", "success"):
        raise ValueError(f"agent.reward must be fac, env or success, got {a.reward!r}")
    _at_least_one(cfg, ("num_envs", "frame_stack", "replay_size", "success_buffer_episodes"))
    updates = a.utd * cfg.num_envs
    if updates < 1 or abs(updates - round(updates)) > 1e-9:
        raise ValueError(f"agent.utd * num_envs must be a whole number >= 1 (updates per "
                         f"iteration of all envs); got {a.utd} * {cfg.num_envs}")
    per_env = cfg.replay_size // cfg.num_envs
    if per_env < a.nstep + cfg.frame_stack + 2:
        raise ValueError(f"replay_size {cfg.replay_size} leaves {per_env} rows per env; too few")
    if a.init not in INITS:
        raise ValueError(f"agent.init must be one of {INITS}, got {a.init!r}")
    if a.encoder_dtype not in ("float32", "bfloat16"):
        raise ValueError(f"agent.encoder_dtype must be float32 or bfloat16, got "
                         f"{a.encoder_dtype!r}")
    if a.encoder_conv not in ENCODER_CONVS:
        raise ValueError(f"agent.encoder_conv must be one of {ENCODER_CONVS}, got "
                         f"{a.encoder_conv!r}")
    if a.success_buffer_rule not in SUCCESS_RULES:
        raise ValueError(f"agent.success_buffer_rule must be one of {SUCCESS_RULES}, got "
                         f"{a.success_buffer_rule!r}")
    if a.batch_size < 1 or a.nstep < 1:
        raise ValueError("batch_size and nstep must be >= 1")
    if a.kl_std < 0:
        raise ValueError(f"agent.kl_std must be >= 0 (0: the actor's std), got {a.kl_std}")
    if a.target_std is not None and a.target_std < 0:
        raise ValueError(f"agent.target_std must be >= 0 or None (the exploration std), got "
                         f"{a.target_std}")


def build_priors(cfg: TrainConfig) -> dict:
    """The config's three priors by name: {"policy", "value", "success"}. Their `params` are
    pytree leaves (corruption and noise rates, value scale, weights), so runs whose prior
    specs differ only in numbers can share a program: pass each run's params to `init`.
    Errors name the config field."""
    import priors

    makers = {"policy": lambda s: priors.make_policy(s, cfg.task),
              "value": lambda s: priors.make_value(s, cfg.task),
              "success": lambda s: priors.make_success(s, cfg.task)}
    out = {}
    for kind, make in makers.items():
        spec = getattr(cfg.prior, kind)
        try:
            out[kind] = make(spec)
        except (ValueError, FileNotFoundError) as e:
            raise type(e)(f"prior.{kind}={spec!r}: {e}") from None
    return out


def resolve(cfg: TrainConfig) -> dict:
    """`validate`, then `build_priors`: the config checked and its priors built, what
    `make_train` does first (and a sweep's planning, before any program exists)."""
    validate(cfg)
    return build_priors(cfg)


# fields renamed since config.json files were first written: old name -> today's
RENAMED = {"obs": "obs_type"}


def upgrade_config_dict(d: dict) -> dict:
    """A config.json dict with today's field names (RENAMED); the values are unchanged."""
    return {RENAMED.get(k, k): v for k, v in d.items()}


def config_from_dict(d: dict) -> TrainConfig:
    """Inverse of dataclasses.asdict (config.json -> TrainConfig); reads files written before a
    field's rename too (`upgrade_config_dict`)."""
    d = upgrade_config_dict(d)
    d["agent"] = AgentConfig(**d.get("agent", {}))
    d["prior"] = PriorConfig(**d.get("prior", {}))
    return TrainConfig(**d)
