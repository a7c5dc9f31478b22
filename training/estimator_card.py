"""The estimator's model card (Markdown) from its ``card.json``."""

from __future__ import annotations

GOALS = "boundary error median <= 0.02 m/s and p95 <= 0.06 m/s, unsafe rate <= 1 %"
COLUMNS = (
    ("boundary_error_median", "error median (m/s)", "{:.2g}"),
    ("boundary_error_p95", "error p95 (m/s)", "{:.2g}"),
    ("accuracy", "accuracy", "{:.3f}"),
    ("accuracy_near", "accuracy near (+-0.05 m/s)", "{:.3f}"),
    ("unsafe_rate", "unsafe rate", "{:.3f}"),
    ("ece", "ECE", "{:.3f}"),
)


def metrics_table(metrics: dict) -> str:
    """One Markdown table: a row per (held-out set, predictor)."""
    head = "| set | predictor | states (near, falling) | " + " | ".join(c[1] for c in COLUMNS)
    lines = [head + " |", "|" + "---|" * (3 + len(COLUMNS))]
    for subset, by_predictor in metrics.items():
        for name, m in by_predictor.items():
            cells = [("-" if m.get(k) is None else fmt.format(m[k])) for k, _, fmt in COLUMNS]
            counts = f"{m['states']} ({m['near_states']}, {m['falling_states']})"
            lines.append(f"| {subset} | {name} | {counts} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _active(card: dict) -> str:
    """The active-learning round's lines (empty without one)."""
    act = card.get("active")
    if not act:
        return ""
    st = act["states"]
    return f"""- active learning (`bobgym.training.estimator_active`): {st["states"]} states of a
  pool of {st["pool"]} (the training pushes, other seeds) where the first ensemble was least
  sure (smallest calibrated logit), labeled and trained on with the rest: rays {act["rays"]}.
  The first ensemble's metrics are the card's `metrics_before_active`.
"""


def model_card(card: dict) -> str:
    """The card's Markdown text."""
    from bobgym import catalogue

    t = card["train_config"]
    lip = catalogue.model(card["model"]).family == catalogue.LIP
    body = "the point mass (the LIP's one body)" if lip else "the thigh"
    return f"""# Balance estimator: `{card["model"]}`

Predicts, for a whole-body state of `{card["env"]}` (qpos, qvel, COM, COM velocity, contact
mode), the class (`balanced` / `falling`: a standing model has no `steppable` class) and the
recovery margin along the state's own velocity ray, with a calibrated confidence
(`bobgym.estimator`, `docs/estimator.md`). Model hash `{card["model_hash"]}` (an estimator for
another hash is refused); bobgym {card["version"]}.

## Training data
Ground truth: the labeler's ray margins (`bobgym label`, env contact profile) of states that
`{card["env"]}` visits under the baseline and the shipped agents with random pushes, post-push
states of the protocol pulse, and random velocity directions (`bobgym.training.estimator_data`).
Each labeled ray labels every state on its line; the samples are drawn at the visited state, near
both ends and across the line (`bobgym.training.estimator_set`).

- states per split: {", ".join(f"{k} {v['states']}" for k, v in card["states"].items())}
- labeled rays (unknown: a solver failure, left out): {card["rays"]}
- samples: {card["samples"]}
- `test`: the same push distribution on other seeds, never trained on; `shift`: pushes on
  {body} with pulses of 20-50 ms (random) and 50 or 200 ms (post-push).
{_active(card)}
## Model
An ensemble of {t["members"]} MLPs (2 x {t["hidden"]} ReLU), {t["epochs"]} epochs, bootstrap over
rays; confidence `sigmoid(m / sqrt((a s)^2 + b^2))` with (a, b) = {card["calibration"]} fitted on
validation chains.

## Metrics (held-out; `visited`: the env's own states, `all`: with the ray samples)
Goals: {GOALS}.

{metrics_table(card["metrics"])}

Reproduce: `{card["command"]}`. The labels took {card["label_cpu_s"] / 3600:.2f} CPU-hours of
solves (median {card["label_median_s"]:.1f} s per state, 2-core machine); the invocation that wrote
this card took {card["train_wall_s"] / 60:.0f} min (stages already done are resumed). Re-check:
`bobgym estimate --model {card["model"]} --evaluate --json`.
"""
