"""Common random numbers: a participant meets the same luck in every feedback mode.

A paired comparison of two modes (adaptive against the best fixed one) is the modes'
difference only if everything random that is not the mode is drawn the same way in
both trials of a participant. The participant's seed already fixes the human model's
streams (one per kind of choice) and the robot's legs; `seeded_backend` does it for a
simulated LLM (`degraded:`): its latencies and errors come from streams per request
kind, seeded here by the participant's seed, so the n-th assignment of a trial is as
late and as wrong in every mode, and different participants meet different luck.
"""

from __future__ import annotations

SEEDED_BACKENDS = ("degraded",)
"""Backend names whose `seed` parameter sets their random draws (`NAME:INNER?seed=N`)."""


def seeded_backend(backend: str, seed: int) -> str:
    """The backend spec with the participant's seed, for backends that draw at random.

    Without it a `degraded:` backend's own `seed` is the same in every trial, and every
    participant would meet the same robot luck (the n-th assignment equally late and
    wrong for all): one draw for the whole study. An explicit `seed=` is kept.
    """
    if backend.split(":", 1)[0] not in SEEDED_BACKENDS or "seed=" in backend:
        return backend
    if ":" not in backend:
        backend += ":"
    return f"{backend}{'&' if '?' in backend else '?'}seed={seed}"
