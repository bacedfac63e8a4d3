"""The other chef of the single-agent env: the HRT-ML robot, a simulated human, or a policy.

- `"robot"`: a `Session` runs the robot people play with (Coordinator, Manager, the chosen
  feedback mode and backend); the learner is its human, a `HumanSource` that plays the
  env's action and never types. While the robot waits for an answer the kitchen pauses, as
  in play; a learner that does not answer lets the session drop the question
  (`MAX_QUESTION_WAIT` polls), all within one env step.
- a registered human model (`"greedy"`, `"follower"`, `"sim"`, ...): the model plays the
  human's seat in a `Session`, so it sees the plan on screen and hears the robot as in
  evaluation; the learner is the robot's legs (its Coordinator and Manager still plan and
  talk).
- a callable `policy(observation) -> action`, or `"random"` / `"stay"`: no Session; the
  policy sees its own chef's observation.

A Session partner writes each tick to a one-tick sink, from which the env reads the joint
action; the env then takes the same step in its own kitchen, so its state and events (for
the shaped reward) are the session's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from hrtml_plugins.envs.game import ENV_ACTIONS, EnvError, Game, action_name

from hrtml_core.framework.dialogue import MAX_QUESTION_WAIT
from hrtml_core.framework.humans import HumanView, RobotMessage
from hrtml_core.framework.records import TickRecord, TrialInfo
from hrtml_core.framework.session import Session, SessionConfig
from hrtml_core.kitchen.state import StepResult
from hrtml_core.plugins import HrtmlPluginManager

FIXED_POLICIES = ("random", "stay")


class LearnerHuman:
    """The human seat played by the learner: the env's action, no chat."""

    def __init__(self) -> None:
        self.action = "stay"
        self.heard: list[RobotMessage] = []

    def act(self, view: HumanView) -> str:
        return self.action

    def take_messages(self, view: HumanView) -> list[str]:
        return []

    def hear(self, message: RobotMessage) -> None:
        self.heard.append(message)


class LearnerLegs:
    """The robot's legs played by the learner (`RobotAgent.act`'s signature)."""

    def __init__(self) -> None:
        self.action = "stay"

    def act(self, state, graph, subtask_id, human_targets=()) -> str:
        return self.action


class LastTick:
    """A `TrialSink` that keeps only the last tick's record."""

    def __init__(self) -> None:
        self.record: TickRecord | None = None

    def start_trial(self, info: TrialInfo) -> int:
        return 1

    def record_tick(self, trial_id: int, record: TickRecord) -> None:
        self.record = record

    def finish_trial(self, trial_id: int, score: int, soups: int,
                     status: str = "finished") -> None:
        pass


class SessionPartner:
    """The robot (learner: human) or a human model (learner: robot), through a Session."""

    def __init__(self, partner: str, learner: str, *, mode: str, backend: str, planner: str,
                 params: dict[str, Any] | None, pm: HrtmlPluginManager) -> None:
        self.partner, self.learner, self.pm = partner, learner, pm
        self.mode, self.backend, self.planner, self.params = mode, backend, planner, params
        if partner != "robot":
            pm.registry("human_model").get(partner)  # an unknown name fails here, listing all
        self.session: Session | None = None
        self._said = 0

    def reset(self, game: Game, seed: int) -> None:
        self.close()
        layout = game.layout
        config = SessionConfig(
            layout=layout.name, mode=self.mode, backend=self.backend, planner=self.planner,
            human="env-learner" if self.partner == "robot" else self.partner, seed=seed,
            seconds=game.horizon * layout.trial.tick_seconds)
        self.sink = LastTick()
        if self.partner == "robot":
            self.legs: LearnerHuman | LearnerLegs = LearnerHuman()
            human: Any = self.legs
        else:
            factory = self.pm.registry("human_model").get(self.partner)
            human = factory(layout, layout.seats.human, seed, self.params)
            self.legs = LearnerLegs()
        self.session = Session(config, human, pm=self.pm, sink=self.sink, layout=layout)
        if self.partner != "robot":
            self.session.agent = self.legs  # the learner walks for the robot
        self.session.start()
        self._said = 0

    def step(self, game: Game, action: str) -> tuple[StepResult, tuple[float, float], dict]:
        session = self.session
        assert session is not None, "reset first"
        self.legs.action = action
        tick = session.state.timestep
        for _ in range(MAX_QUESTION_WAIT + 50):
            session.tick()
            if session.state.timestep != tick or session.done:
                break
        else:
            raise EnvError(f"the session did not advance past tick {tick}")
        record = self.sink.record
        assert record is not None and record.tick == tick
        joint = game.seats.joint({"robot": record.robot_action, "human": record.human_action})
        result, shaped = game.step(joint)
        new = session.dialogue[self._said:]
        self._said = len(session.dialogue)
        partner_role = "human" if self.learner == "robot" else "robot"
        info = {"partner_action": ENV_ACTIONS.index(getattr(record, f"{partner_role}_action")),
                "robot_messages": [(m.kind, m.text) for m in new],
                "instruction": session.shown_instruction}
        if game.over:
            self.close()
        return result, shaped, info

    def close(self) -> None:
        if self.session is not None:
            self.session.finish("finished" if self.session.done else "abandoned")
            self.session = None


class PolicyPartner:
    """A fixed policy for the other chef: a callable on its observation, random, or stay."""

    def __init__(self, policy: str | Callable[[Any], Any], learner_chef: int) -> None:
        self.policy = policy
        self.chef = 1 - learner_chef
        self.rng: Any = None

    def reset(self, game: Game, seed: int) -> None:
        import numpy as np

        self.rng = np.random.default_rng(seed)

    def step(self, game: Game, action: str) -> tuple[StepResult, tuple[float, float], dict]:
        if self.policy == "stay":
            theirs = "stay"
        elif self.policy == "random":
            theirs = ENV_ACTIONS[int(self.rng.integers(len(ENV_ACTIONS)))]
        else:
            theirs = action_name(self.policy(game.observe()[self.chef]))
        joint = [action, action]
        joint[self.chef] = theirs
        result, shaped = game.step((joint[0], joint[1]))
        return result, shaped, {"partner_action": ENV_ACTIONS.index(theirs)}

    def close(self) -> None:
        pass
