"""The paper's simulated claims and the committed results that test them: data for
`experiments/paper_table.py`. Sections and figures are numbered as the paper's LaTeX numbers
them (Sec. 4.2 "Manipulation tasks in Simulations", Fig. 6-7; Sec. 4.3 "Ablation Study in
Simulations", Fig. 8; App. A.4 "Running Clock Time Analysis"; App. A.5 "More Ablations
Results", Fig. 13, Tab. 6). Source paths are relative to `paper_table.RESULTS`.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

EIGHT = ("drawer-open", "drawer-close", "button-press-topdown", "window-close", "door-open",
         "door-unlock", "bin-picking", "hammer")
SEVEN = tuple(t for t in EIGHT if t != "bin-picking")  # the paper's 100k-frame tasks
SIX = tuple(t for t in SEVEN if t != "hammer")  # the clean-prior ablation grid's tasks
STAB = ("drawer-close", "door-open", "window-close")
# App. A.5, Tab. 6: the distilled prior policy's own success per task
PAPER_PRIOR = {"bin-picking": 0.0, "button-press-topdown": 0.45, "door-open": 0.0,
               "door-unlock": 0.0, "drawer-close": 0.10, "drawer-open": 0.05, "hammer": 0.15,
               "window-close": 0.30}
# code changes that alter learning (docs/results.md, "What changed since a result was
# measured"): commit, its time, what
CHANGES = (("45393b9", "2026-12-18T10:46", "unclipped behaviour noise"),
           ("2aabde5", "2026-12-23T14:20", "success buffer: any step"),
           ("6120778", "2026-12-23T18:31", "DrQ-v2's initialisation"))


@dataclass(frozen=True)
class Source:
    """Committed result files, how to read them and the setting they were made in."""
    paths: tuple[str, ...]
    format: str  # summary (a sweep's summary.csv), probe (eval_probe JSONL), curve (one CSV)
    commit: str
    code_date: str  # the commit's time, ISO: compared with CHANGES
    obs: str = "state"
    hidden: int = 1024
    policy: str = "expert"
    value: str = "oracle"
    success: str = "ground-truth"
    card: str = ""  # where no report.md or NOTES.md names it
    task: str | None = None  # probe / curve files: the task and variant they hold
    variant: str | None = None


@dataclass(frozen=True)
class Evidence:
    """One row: a source, the comparison (`paper_table.TESTS`) on these variants and tasks;
    without a source, the command that would make it."""
    source: Source | None
    test: str = ""
    variants: tuple[str, ...] = ()
    tasks: tuple[str, ...] = ()
    need: str = "all"  # all / most tasks
    prior_alone: str = ""  # far_below: the prior whose own rate FAC is compared with
    note: str = ""
    setting: str = ""  # not run: the setting it would have
    command: str = ""


@dataclass(frozen=True)
class Claim:
    id: str
    statement: str
    paper_setting: str
    evidence: tuple[Evidence, ...]
    tasks: tuple[str, ...] = EIGHT
    budget: int = 100_000
    priors_matter: bool = True


ABLATION = Source(("gpu/h100-2026-12-22/state/prior-ablation",), "summary", "2252e80",
                  "2026-12-22T11:55")
STABILITY = Source(("gpu/h100-2026-12-24/state/stability",), "summary", "ae0bcfd/3baedc9",
                   "2026-12-23T23:03")
STABILITY_NOISY = Source(STABILITY.paths, "summary", STABILITY.commit, STABILITY.code_date,
                         policy="expert+discretize+uniform(0.5)")
PIXELS = Source(("gpu/fac-pixels-drawer-close-h200.csv", "gpu/fac-pixels-door-open-h200.csv"),
                "curve", "db36693", "2026-12-14T15:48", obs="pixels", card="1 x NVIDIA H200",
                task=("drawer-close", "door-open"), variant="FAC")
PIXEL_NOISE = Source(("gpu/h200-2026-12-15/policy-noise-door-open-partial.csv",), "curve",
                     "5e6916c", "2026-12-15T10:48", obs="pixels", task="door-open")
BIN_PICKING = Source(("stability/probe/bin-picking-expert-actor-std-400k.jsonl",), "probe",
                     "f87ea91", "2026-12-18T18:44", hidden=256, card="2-core CPU",
                     task="bin-picking", variant="FAC")
HAMMER = Source(("stability/probe/hammer-expert-actor-std-100k.jsonl",), "probe", "4fa1fb1",
                "2026-12-18T15:54", hidden=256, card="2-core CPU", task="hammer",
                variant="FAC")
BASELINES = Source(("baselines-state/summary-fac-drqv2-drawer-close.csv",
                    "baselines-state/summary-fac-drqv2-door-open.csv"), "summary", "cab87c2",
                   "2026-12-15T12:01", hidden=256, card="2-core CPU")
CPU_NOISE = Source(("cpu/policy-noise",), "summary", "e686b23", "2026-12-14T19:21", hidden=256)
CPU_NOISE_DOOR = Source(("cpu/door-open/policy-noise",), "summary", "1ad5db0",
                        "2026-12-14T22:23", hidden=256)
STATE_MAIN = Source(("gpu/h100-2026-12-24/state/main",), "summary", "bee0816/5361c60",
                    "2026-12-24T19:50", policy="weak", value="VIP (state)")
PIXEL_MAIN_CMD = "fac sweep main --set obs_type=pixels"
# the state `main` grid on its seven 100k-frame tasks: six on the H100, hammer on the CPU,
# door-unlock's DrQ-v2 warm-up on an H200
STATE_MAIN_7 = replace(STATE_MAIN, paths=STATE_MAIN.paths + (
    "cpu/state-main-hammer", "gpu/h200-2026-12-25/state/main-door-unlock-warmup"),
    commit="bee0816/5361c60 (hammer: eecea39/9d6704b; door-unlock warm-up: e4f6b98)",
    card="1 x NVIDIA H100 80GB HBM3 (hammer: 2-core CPU, C engine; door-unlock's DrQ-v2 "
    "warm-up: 1 x NVIDIA H200)")
# the prior-ablation grid with the paper-like priors (the H100's ABLATION had expert + oracle):
# six tasks on an H200, hammer on an H100 and (w/o value prior) the CPU
STATE_ABLATION = Source(("gpu/h200-2026-12-25/state/prior-ablation",
                         "gpu/h100-2026-12-25/state/prior-ablation-hammer",
                         "cpu/state-prior-ablation-hammer"), "summary",
                        "e4f6b98 (hammer: 67ed0be; its w/o value prior: e4f6b98)",
                        "2026-12-25T03:13", policy="weak", value="VIP (state)",
                        card="1 x NVIDIA H200 (hammer: 1 x NVIDIA H100 80GB HBM3; its w/o "
                        "value prior: 2-core CPU, C engine)")
# the policy-noise grid: the expert corrupted, VIP (state) value, ground-truth success
# (three tasks on an H100, four on an H200)
STATE_NOISE = Source(("gpu/h100-2026-12-25/state/policy-noise",
                      "gpu/h200-2026-12-25/state/policy-noise"), "summary",
                     "67ed0be (window-close, door-open, door-unlock, hammer: 0d61401)",
                     "2026-12-25T05:18", value="VIP (state)", card="1 x NVIDIA H100 80GB HBM3 "
                     "(window-close, door-open, door-unlock, hammer: 1 x NVIDIA H200)")
STATE_NOISE_UNIFORM = replace(STATE_NOISE, policy="expert+discretize+uniform(0.5)")
# the success-only grid: its FAC runs are the state prior-ablation grid's FAC runs
STATE_SUCCESS_ONLY = Source(("gpu/h100-2026-12-25/state/success-only",), "summary",
                            "67ed0be (FAC on six tasks: e4f6b98)", "2026-12-25T05:18",
                            policy="weak", value="VIP (state)", card="1 x NVIDIA H100 80GB "
                            "HBM3 (FAC on six tasks: 1 x NVIDIA H200)")
DRQV2_SUCCESS_ONLY = replace(STATE_SUCCESS_ONLY, commit="67ed0be", policy="none",
                             card="1 x NVIDIA H100 80GB HBM3")
# the success-noise grid: the paper-like FAC with its success prior swapped
STATE_SUCCESS_NOISE = Source(("gpu/h200-2026-12-25/state/success-noise",
                              "gpu/h100-2026-12-25/state/success-noise",
                              "cpu/success-noise-replay"), "summary",
                             "0d61401 (`learned` on five tasks: e561e5b; `learned on replay`: "
                             "995a3c1, window-close 883740b, button-press-topdown 6e6ee90)",
                             "2026-12-25T08:08",
                             policy="weak", value="VIP (state)", success="the variant's",
                             card="1 x NVIDIA H200 (`learned` on button-press-topdown, "
                             "window-close, door-open, door-unlock, hammer: 1 x NVIDIA H100 80GB "
                             "HBM3; `learned on replay`: a 2-core CPU)")
# the tasks whose `learned on replay` runs are committed
REPLAY_TASKS = ("drawer-open", "button-press-topdown", "window-close")
CPU_VIP = Source(("cpu/door-open/prior-ablation-vip",), "summary", "d10e8b8",
                 "2026-12-15T00:44", hidden=256, value="VIP (state, door-open)")

FAC, NOISY = "FAC expert, actor std", "FAC main prior, actor std"
ABL = ("FAC", "w/o policy prior", "w/o value prior", "w/o success prior", "w/o success buffer")
PIXELS_SETTING = "pixels, VIP value, distilled prior (0-45% alone), ground-truth success"

MAIN = (
    Claim("fac-100k", "FAC reaches 100% on 7 of the 8 tasks within 100k frames",
          f"Sec. 4.2, Fig. 6; {PIXELS_SETTING}, 3 seeds", (
              Evidence(STATE_ABLATION, "solves", ("FAC",), SEVEN,
                       note="the state prior-ablation grid"),
              Evidence(ABLATION, "solves", ("FAC",), SIX),
              Evidence(STABILITY, "solves", (FAC,), STAB),
              Evidence(HAMMER, "solves", ("FAC",), ("hammer",)),
              Evidence(PIXELS, "solves", ("FAC",), ("drawer-close", "door-open")),
              Evidence(STATE_MAIN_7, "solves", ("FAC",), SEVEN, note="the state `main` grid"),
              Evidence(None, setting="pixels, `weak` policy prior (alone: the table below), "
                       "pixel VIP value, ground-truth success, 3 seeds",
                       command=PIXEL_MAIN_CMD)), tasks=SEVEN),
    Claim("fac-1h", "FAC's 100k frames take about an hour of training (1h11m17s on average)",
          "Sec. 1, App. A.4; pixels, one RTX 3090", (
              Evidence(PIXELS, "wall_under", ("FAC",), ("drawer-close", "door-open"),
                       note="one run at a time, compiles included"),), tasks=SEVEN,
          priors_matter=False),
    Claim("bin-picking-400k", "bin-picking reaches 100% within 400k frames",
          "Sec. 4.2; as above, a 1M-frame budget", (
              Evidence(BIN_PICKING, "solves", ("FAC",), ("bin-picking",)),),
          tasks=("bin-picking",), budget=400_000),
    Claim("drqv2", "DrQ-v2 (dense reward) fails to reach 100% on most tasks and learns much "
          "slower than FAC", "Sec. 4.2, Fig. 6; pixels, 1M frames", (
              Evidence(BASELINES, "slower", ("FAC (expert)", "DrQ-v2"),
                       ("drawer-close", "door-open")),
              Evidence(STATE_MAIN_7, "slower", ("FAC", "DrQ-v2"), SEVEN),
              Evidence(None, command=PIXEL_MAIN_CMD)), priors_matter=False),
    Claim("drqv2-warmup", "DrQ-v2 warmed up with 10 prior demos improves on DrQ-v2 but stays "
          "behind FAC", "Sec. 4.2, Fig. 7; pixels", (
              Evidence(STATE_MAIN_7, "below", ("DrQ-v2 warm-up", "DrQ-v2"), SEVEN, need="most",
                       note="DrQ-v2 warm-up vs DrQ-v2, mean success over the run"),
              Evidence(STATE_MAIN_7, "below", ("FAC", "DrQ-v2 warm-up"), SEVEN,
                       note="FAC vs DrQ-v2 warm-up, mean success over the run"),
              Evidence(None, command=PIXEL_MAIN_CMD))),
    Claim("r3m-vip", "DrQ-v2 with R3M or VIP backbones does worse than DrQ-v2",
          "Sec. 4.2, Fig. 6; pixels, dense reward", (
              Evidence(None, note="no R3M or VIP encoder in fac-jax",
                       command="not implemented"),), priors_matter=False),
    Claim("prior-alone", "the distilled prior and UniPi alone are far below FAC",
          "Sec. 4.2, Fig. 6; the prior 0-45% alone (Tab. 6)", (
              Evidence(STABILITY_NOISY, "far_below", (NOISY,), STAB,
                       prior_alone="expert+discretize+uniform(0.5)"),
              Evidence(STATE_MAIN_7, "far_below", ("FAC",), SEVEN, prior_alone="weak"),
              Evidence(None, command=PIXEL_MAIN_CMD)), tasks=EIGHT),
    Claim("unipi-distilled", "UniPi outperforms the distilled prior on most tasks",
          "Sec. 4.2, Fig. 6; both without interaction", (
              Evidence(None, note="no UniPi here; our distilled prior is fitted to "
                       "`expert+uniform(0.2)` (priors/weights/distilled.json)",
                       command="python -m experiments.prior_rates --policies "
                       "\"expert+uniform(0.2)\" distilled"),)),
)
NO_SUCC = ("w/o success prior",) + tuple(v for v in ABL if v != "w/o success prior")


def on_both_grids(test: str, variants: tuple[str, ...], note: str) -> tuple[Evidence, ...]:
    """One Fig. 8a comparison on both state prior-ablation grids (paper-like priors on seven
    tasks, then the clean ones on six), on most of their tasks."""
    return tuple(Evidence(src, test, variants, tasks, need="most", note=note)
                 for src, tasks in ((STATE_ABLATION, SEVEN), (ABLATION, SIX)))


ABLATIONS = (
    Claim("no-success-prior", "removing the success prior hurts most (drops or fails)",
          f"Sec. 4.3, Fig. 8a; {PIXELS_SETTING}", (
              *on_both_grids("lowest", NO_SUCC, "mean success over the run"),
              Evidence(CPU_VIP, "lowest", NO_SUCC, ("door-open",),
                       note="mean success over the run")), tasks=SEVEN),
    Claim("no-policy-prior", "without the policy prior learning is slower on most tasks",
          "Sec. 4.3, Fig. 8a; as above", on_both_grids(
              "below", ("FAC", "w/o policy prior"),
              "FAC vs w/o policy prior, mean success over the run"), tasks=SEVEN),
    Claim("no-value-prior-buffer", "removing the value prior or the success buffer lowers "
          "sample efficiency", "Sec. 4.3, Fig. 8a; as above", on_both_grids(
              "below", ("FAC", "w/o value prior", "w/o success buffer"),
              "FAC vs w/o value prior / w/o success buffer, mean success over the run"),
          tasks=SEVEN),
    Claim("all-priors-best", "all priors together are best", "Sec. 4.3, Fig. 8a; as above",
          on_both_grids("highest", ABL, "FAC's mean success over the run"), tasks=SEVEN),
    Claim("discretized", "a discretized prior does about as well as the original one",
          "Sec. 4.3, Fig. 8b1; the distilled prior discretized", (
              Evidence(STATE_NOISE, "similar", ("clean", "discretized"), SEVEN,
                       note="discretized vs clean, mean success over the run"),
              Evidence(CPU_NOISE, "similar", ("clean", "discretized"), ("drawer-close",),
                       note="discretized vs clean, mean success over the run"),
              Evidence(CPU_NOISE_DOOR, "similar", ("clean", "discretized"), ("door-open",),
                       note="discretized vs clean, mean success over the run")),
          tasks=SEVEN),
    Claim("uniform-noise", "uniform noise on the discretized prior slows learning, but with "
          "50% FAC still reaches 100% on many tasks", "Sec. 4.3, Fig. 8b1; as above", (
              Evidence(STATE_NOISE_UNIFORM, "noisy_solves", ("clean", "disc+uniform(0.5)"),
                       SEVEN, note="disc+uniform(0.5) vs clean, mean success over the run"),
              Evidence(STABILITY_NOISY, "noisy_solves", (FAC, NOISY), STAB,
                       note="disc+uniform(0.5) vs clean, mean success over the run"),
              Evidence(CPU_NOISE_DOOR, "noisy_solves", ("clean", "disc+uniform(0.5)"),
                       ("door-open",), note="mean success over the run")), tasks=EIGHT),
    Claim("inverted", "a 20%-inverted prior still works; 50%-inverted struggles",
          "Sec. 4.3, Fig. 8b2; as above", (
              Evidence(STATE_NOISE, "invert", ("invert(0.2)", "invert(0.5)"), SEVEN),
              Evidence(PIXEL_NOISE, "invert", ("invert(0.2)", "invert(0.5)"), ("door-open",)),
              Evidence(CPU_NOISE, "invert", ("invert(0.2)", "invert(0.5)"), ("drawer-close",)),
              Evidence(CPU_NOISE_DOOR, "invert", ("invert(0.2)", "invert(0.5)"),
                       ("door-open",))), tasks=EIGHT),
    Claim("learned-success", "a learned success model (1.7% FP, 9.9% FN) costs little against "
          "the ground truth and beats no success reward", "Sec. 4.3, Fig. 8c; pixels", (
              Evidence(STATE_SUCCESS_NOISE, "similar", ("ground truth", "learned"),
                       ("drawer-open",), note="our learned classifier, distilled from scripted "
                       "rollouts (the paper's: from replay data), vs ground truth, mean "
                       "success over the run"),
              Evidence(STATE_SUCCESS_NOISE, "similar", ("ground truth", "noisy 1.7%/9.9%"),
                       ("drawer-open",), note="the paper's error rates as independent flips "
                       "vs ground truth, mean success over the run"),
              Evidence(STATE_SUCCESS_NOISE, "below", ("learned", "w/o success prior"),
                       ("drawer-open",), note="learned vs w/o success prior, mean success "
                       "over the run"),
              Evidence(STATE_SUCCESS_NOISE, "solves", ("learned",), SEVEN,
                       note="the scripted-rollout classifier on every task (ground truth in "
                       "the same setting: the state prior-ablation grid's FAC, 7 of 7)"),
              Evidence(STATE_SUCCESS_NOISE, "similar", ("ground truth", "learned on replay"),
                       ("drawer-open",), note="the classifier trained on FAC runs' replay (the "
                       "paper's way; 1.3% FP / 3.4% FN held out) vs ground truth, mean success "
                       "over the run"),
              Evidence(STATE_SUCCESS_NOISE, "below", ("learned on replay", "w/o success prior"),
                       ("drawer-open",), note="learned on replay vs w/o success prior, mean "
                       "success over the run"),
              Evidence(STATE_SUCCESS_NOISE, "solves", ("learned on replay",), REPLAY_TASKS,
                       note="the classifier trained on FAC runs' replay, where it has run (the "
                       "scripted-rollout one: 0 of 3 on each)"),
              Evidence(None, setting="state, the grid's `learned on replay` variant on the "
                       "other four tasks, 3 seeds", command="fac sweep success-noise"),
              Evidence(None, setting="pixels, 3 seeds, all eight tasks",
                       command="fac sweep success-noise --set obs_type=pixels")), tasks=SEVEN),
)
APPENDIX = (
    Claim("wall-time", "FAC takes about 2x DrQ-v2's wall time (1h11m17s against 32m2s for "
          "100k steps)", "App. A.4; pixels, one RTX 3090, 3 seeds per task", (
              Evidence(BASELINES, "wall_ratio", ("FAC (expert)", "DrQ-v2"),
                       ("drawer-close", "door-open"), note="whole runs, compiles included, "
                       "the CPU shared"),
              Evidence(STATE_MAIN_7, "wall_ratio", ("FAC", "DrQ-v2"), SEVEN,
                       note="a program's wall time (its 3 runs vmapped), compiles "
                       "included; on the GPU 4-5 programs side by side, hammer one at a time "
                       "on the CPU"),
              Evidence(None, setting="pixels, paper sizes, 3 seeds, FAC beside DrQ-v2",
                       command="fac sweep main --set obs_type=pixels")),
          priors_matter=False),
    Claim("drqv2-2-of-8", "DrQ-v2 solves only 2 of 8 tasks within 200k frames",
          "App. A.4; pixels, dense reward", (
              Evidence(BASELINES, "few_solved", ("DrQ-v2",), ("drawer-close", "door-open")),
              Evidence(STATE_MAIN_7, "few_solved", ("DrQ-v2",), SEVEN)),
          budget=200_000, priors_matter=False),
    Claim("success-only", "on the 0/1 success reward alone DrQ-v2*, ALIX* and TACO* fail on "
          "bin-picking and door-open; FAC solves all", "App. A.5, Fig. 13; pixels", (
              Evidence(STATE_SUCCESS_ONLY, "solves", ("FAC",), SEVEN),
              Evidence(DRQV2_SUCCESS_ONLY, "fails", ("DrQ-v2*",), ("door-open",),
                       note="bin-picking not run; ALIX and TACO are not implemented"),
              Evidence(None, setting="pixels, 3 seeds",
                       command="fac sweep success-only --set obs_type=pixels")), tasks=EIGHT),
    Claim("bc", "BC on 100 prior demos is no better than the prior itself",
          "App. A.5, Tab. 6; the prior 0-45% alone", (
              Evidence(STATE_MAIN_7, "no_better", ("prior policy", "BC (prior demos)"), SEVEN,
                       need="most", note="BC vs the prior alone, mean success over the run"),
              Evidence(None, command=PIXEL_MAIN_CMD)), budget=0),
)
SECTIONS = (("Sec. 4.2, Manipulation tasks in Simulations (Fig. 6-7)", MAIN),
            ("Sec. 4.3, Ablation Study in Simulations (Fig. 8)", ABLATIONS),
            ("App. A.4 Running Clock Time Analysis and A.5 More Ablations Results", APPENDIX))
