"""The study protocol as data: load it, expand it for one participant, derive progress.

A protocol (TOML, `protocol.toml` ships with the package) lists steps: pages of
questions, the tutorial (one practice trial per mode), the trials (every layout
x mode in an order seeded by the participant's id, each followed by ratings).
Progress is never stored as such: it is derived from the store, from the
survey answers (a page or rating is done when its `step:<id>` marker is) and
the participant's finished trials (tagged with their step id).
"""

from __future__ import annotations

import random
import re
import tomllib
from dataclasses import dataclass, field
from hashlib import sha256
from importlib import resources
from pathlib import Path
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from hrtml_core.plugins import HrtmlPluginManager
from hrtml_core.web import WebError

PARTICIPANT = re.compile(r"^[A-Za-z0-9_.\-]{1,40}$")
STEP_MARK = "step:"


class Question(BaseModel):
    model_config = ConfigDict(extra="forbid")

    id: str = Field(pattern=r"^[A-Za-z0-9_.\-]+$")
    type: Literal["scale", "choice", "number", "text", "consent", "preferred"]
    text: str
    required: bool = True
    min: float | None = None
    max: float | None = None
    labels: list[str] = Field(default_factory=list)
    """A scale's two end labels, or a choice's shown labels (one per option)."""
    options: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _complete(self) -> Question:
        if self.type == "scale" and (self.min is None or self.max is None):
            raise ValueError(f"scale question {self.id!r} needs min and max")
        if self.type == "choice" and not self.options:
            raise ValueError(f"choice question {self.id!r} needs options")
        return self

    def check(self, value: Any) -> Any:
        """The value to store, or ValueError saying what is wrong with it."""
        if value is None or value == "":
            if self.required:
                raise ValueError(f"{self.id}: an answer is required")
            return None
        if self.type in ("scale", "number"):
            if isinstance(value, bool) or not isinstance(value, int | float):
                raise ValueError(f"{self.id}: a number is expected")
            if self.type == "scale" and value != int(value):
                raise ValueError(f"{self.id}: a whole number is expected")
            if (self.min is not None and value < self.min) or \
                    (self.max is not None and value > self.max):
                raise ValueError(f"{self.id}: between {self.min:g} and {self.max:g}")
            return int(value) if value == int(value) else float(value)
        if not isinstance(value, str):
            raise ValueError(f"{self.id}: text is expected")  # noqa: TRY004 - shown to the tab
        if self.type == "consent" and value != "yes":
            raise ValueError(f"{self.id}: consent is needed to take part")
        if self.type == "choice" and value not in self.options:
            raise ValueError(f"{self.id}: one of {', '.join(self.options)}")
        if len(value) > 2000:
            raise ValueError(f"{self.id}: at most 2000 characters")
        return value


class StepSpec(BaseModel):
    model_config = ConfigDict(extra="forbid")

    kind: Literal["page", "tutorial", "trials"]
    id: str = Field(pattern=r"^[A-Za-z0-9_.\-]+$")
    title: str = ""
    text: str = ""
    questions: list[Question] = Field(default_factory=list)
    ratings: list[Question] = Field(default_factory=list)


class Protocol(BaseModel):
    model_config = ConfigDict(extra="forbid")

    name: str = "study"
    layouts: list[str] = Field(min_length=1)
    modes: list[str] = Field(min_length=1)
    seconds: float = Field(default=60, gt=0)
    order: Literal["random", "layouts_in_order"] = "random"
    tutorial_layout: str = "tutorial"
    tutorial_seconds: float = Field(default=60, gt=0)
    finished_text: str = "You have finished the study. Thank you!"
    mode_names: dict[str, str] = Field(default_factory=dict)
    steps: list[StepSpec] = Field(min_length=1)

    def mode_label(self, mode: str) -> str:
        return self.mode_names.get(mode, mode)


@dataclass
class Step:
    """One concrete step of one participant's study."""

    id: str
    kind: Literal["page", "trial", "rating"]
    title: str
    text: str = ""
    questions: list[Question] = field(default_factory=list)
    layout: str | None = None
    mode: str | None = None
    seconds: float | None = None
    trial_step: str | None = None
    """For a rating: the id of the trial step it rates."""

    def public(self) -> dict[str, Any]:
        return {"id": self.id, "kind": self.kind, "title": self.title, "text": self.text,
                "questions": [q.model_dump() for q in self.questions],
                "layout": self.layout, "mode": self.mode}


def _names(text: str | None) -> list[str] | None:
    if text is None:
        return None
    return list(dict.fromkeys(n.strip() for n in text.split(",") if n.strip()))


def load_protocol(pm: HrtmlPluginManager, path: str | Path | None = None, *,
                  layouts: str | None = None, modes: str | None = None,
                  seconds: float | None = None) -> Protocol:
    """The shipped protocol or a lab's file, with the command's overrides applied."""
    try:
        if path is None:
            text = (resources.files("hrtml_core.web") / "protocol.toml").read_text("utf-8")
        else:
            text = Path(path).read_text(encoding="utf-8")
        data = tomllib.loads(text)
    except (OSError, tomllib.TOMLDecodeError) as error:
        raise WebError(f"cannot read the protocol {path}: {error}") from None
    for key, value in (("layouts", _names(layouts)), ("modes", _names(modes))):
        if value is not None:
            data[key] = value
    if seconds is not None:
        data["seconds"] = data["tutorial_seconds"] = seconds
    try:
        protocol = Protocol.model_validate(data)
    except ValidationError as error:
        first = error.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        raise WebError(f"protocol {path or 'protocol.toml'}: {where}: {first['msg']}") from None
    _check_names(protocol, pm)
    return protocol


def _check_names(protocol: Protocol, pm: HrtmlPluginManager) -> None:
    from hrtml_core.errors import HrtmlError
    from hrtml_core.kitchen.layout_files import load_layout

    try:
        for name in {*protocol.layouts, protocol.tutorial_layout}:
            load_layout(name)
        for mode in protocol.modes:
            pm.registry("feedback_mode").get(mode)
    except (HrtmlError, KeyError) as error:
        raise WebError(f"protocol: {error}") from None


def check_participant(participant: str) -> None:
    if not PARTICIPANT.match(participant):
        raise WebError(f"participant id {participant!r}: use 1-40 letters, digits, _ . -")


def participant_seed(participant: str) -> int:
    return int(sha256(participant.encode()).hexdigest()[:12], 16)


def trial_order(protocol: Protocol, participant: str) -> list[tuple[str, str]]:
    """Every (layout, mode) once, shuffled by a generator seeded with the participant id."""
    rng = random.Random(participant_seed(participant))
    if protocol.order == "layouts_in_order":
        out = []
        for layout in protocol.layouts:
            modes = list(protocol.modes)
            rng.shuffle(modes)
            out += [(layout, m) for m in modes]
        return out
    pairs = [(layout, m) for layout in protocol.layouts for m in protocol.modes]
    rng.shuffle(pairs)
    return pairs


def _expand(question: Question, protocol: Protocol) -> list[Question]:
    if question.type != "preferred":
        return [question]
    labels = [protocol.mode_label(m) for m in protocol.modes]
    return [question.model_copy(update={"id": f"{question.id}:{layout}", "type": "choice",
                                        "text": f"{question.text} ({layout})",
                                        "options": list(protocol.modes), "labels": labels})
            for layout in protocol.layouts]


def plan(protocol: Protocol, participant: str) -> list[Step]:
    """The participant's steps, in order."""
    steps: list[Step] = []
    for spec in protocol.steps:
        if spec.kind == "page":
            questions = [q for question in spec.questions for q in _expand(question, protocol)]
            steps.append(Step(spec.id, "page", spec.title, spec.text, questions))
        elif spec.kind == "tutorial":
            for k, mode in enumerate(protocol.modes, 1):
                steps.append(Step(f"{spec.id}:{mode}", "trial",
                                  f"{spec.title} {k} of {len(protocol.modes)}: "
                                  f"{protocol.mode_label(mode)}", spec.text,
                                  layout=protocol.tutorial_layout, mode=mode,
                                  seconds=protocol.tutorial_seconds))
        else:
            pairs = trial_order(protocol, participant)
            for k, (layout, mode) in enumerate(pairs, 1):
                trial_id = f"{spec.id}:{layout}:{mode}"
                steps.append(Step(trial_id, "trial", f"{spec.title} {k} of {len(pairs)}",
                                  spec.text, layout=layout, mode=mode,
                                  seconds=protocol.seconds))
                if spec.ratings:
                    steps.append(Step(f"rating:{layout}:{mode}", "rating",
                                      f"About game {k} of {len(pairs)}", "",
                                      list(spec.ratings), trial_step=trial_id))
    return steps


@dataclass
class Progress:
    steps: list[Step]
    done: set[str]
    trial_of: dict[str, int]
    """Trial step id -> the id of its finished trial."""
    answers: dict[tuple[int | None, str], Any]
    """Latest answer by (trial id, question id)."""

    @property
    def current(self) -> Step | None:
        return next((s for s in self.steps if s.id not in self.done), None)

    @property
    def finished(self) -> bool:
        return self.current is None


def progress(store: Any, protocol: Protocol, participant: str) -> Progress:
    """Where the participant is, from survey answers and finished trials alone."""
    steps = plan(protocol, participant)
    answers: dict[tuple[int | None, str], Any] = {}
    for a in store.survey_answers(participant=participant):
        answers[(a.trial_id, a.question_id)] = a.answer
    trial_of: dict[str, int] = {}
    for t in store.trials(participant=participant, status="finished"):
        step = (t.settings.get("extra") or {}).get("study_step")
        if step:
            trial_of.setdefault(step, t.id)
    done = set(trial_of)
    for step in steps:
        if step.kind == "page" and answers.get((None, STEP_MARK + step.id)) == "done":
            done.add(step.id)
        if step.kind == "rating":
            tid = trial_of.get(step.trial_step or "")
            if tid is not None and answers.get((tid, STEP_MARK + step.id)) == "done":
                done.add(step.id)
    return Progress(steps, done, trial_of, answers)


def list_lines(db: str, protocol: Protocol) -> list[str]:
    """`hrtml study --list`: every participant in the store and how far they got."""
    from hrtml_core.store import Store

    if not Path(db).exists():
        return [f"no store at {db}: no participants yet"]
    with Store(db) as store:
        people = sorted({a.participant for a in store.survey_answers()}
                        | {t.participant for t in store.trials() if t.participant})
        if not people:
            return [f"{db}: no participants yet"]
        lines = [f"{'participant':<16} {'steps':>7}  where"]
        for person in people:
            p = progress(store, protocol, person)
            done = sum(1 for s in p.steps if s.id in p.done)
            where = "finished" if p.finished else f"at {p.current.id}"
            lines.append(f"{person:<16} {done:>3}/{len(p.steps):<3}  {where}")
    return lines
