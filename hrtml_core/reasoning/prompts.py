"""Prompt sets: the templates LLM backends are prompted with, kept as text files.

A prompt set is a folder:

```
my_set/
  set.toml                 optional: description = "..."
  generate_graph.txt       one file per template (TEMPLATE_NAMES), all required
  classify_message.txt
  revise_graph_1.txt       revise, query type 1 (structure change)
  revise_graph_2.txt       revise, query type 2 (preference)
  revise_graph_3.txt       revise, query type 3 (temporary subtask)
  suggest.txt
  assign.txt
  judge_status.txt
  _procedure.txt           partials: "_name.txt" is available to templates as $name
```

A template file is a list of chat messages, each opened by a line holding only
``[system]``, ``[user]`` or ``[assistant]``. Text is substituted with Python's
``string.Template``: ``$name`` or ``${name}``, ``$$`` for a literal dollar sign.
Variables are the ones in :data:`VARIABLES` plus the set's partials (partials
may use the variables, not other partials). Everything is checked when the set
is loaded: a missing or unknown template, an unknown section, an undefined
variable or a stray ``$`` is a :class:`PromptSetError` naming the file and line.

Sets are registered by name through the ``register_prompt_sets`` hook (the built-in
``default`` set is data in ``prompts/default/``, registered by ``hrtml_prompts``), or
used directly as a folder: :func:`resolve_prompt_set` takes either.
"""

from __future__ import annotations

import re
import string
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from hrtml_core.errors import HrtmlError
from hrtml_core.reasoning.prompt_text import compact_line, compact_schema, context_variables
from hrtml_core.reasoning.requests import Context, RequestKind

if TYPE_CHECKING:
    from hrtml_core.plugins import HrtmlPluginManager
    from hrtml_core.reasoning.caller import Renderer

DEFAULT_SET = "default"
"""The registered set used when none is named."""

ROLES = ("system", "user", "assistant")
_SECTION = re.compile(r"^\[(\w+)\]\s*$")

TEMPLATE_NAMES: tuple[str, ...] = (
    "generate_graph",
    "classify_message",
    "revise_graph_1",
    "revise_graph_2",
    "revise_graph_3",
    "suggest",
    "assign",
    "judge_status",
)
"""Every template a prompt set must have."""

VARIABLES: dict[str, str] = {
    "schema": "the JSON schema of the answer (compact, from the request's response model)",
    "kind": "the request kind (generate_graph, classify_message, ...)",
    "layout": "the layout's name",
    "tick": "the current tick",
    "ticks_left": "ticks left in the trial",
    "recipe": "the soup to cook now, with its points",
    "positions": "the kitchen, one line per position: id, what it is, its cell, what is on it",
    "picture": "the kitchen drawn as a grid, with the chefs",
    "chefs": "both chefs' states, one line each",
    "robot": "the robot's state: cell, facing, what it holds, its subtask",
    "human": "the human's state: cell, facing, what they hold, their subtask",
    "free": "the chefs waiting for a subtask (\"robot\", \"human\", \"robot and human\", \"nobody\")",
    "graph": "the current subtask graph, one line per subtask, then the edge costs",
    "open_subtasks": "the subtasks that may be assigned now (READY_TO_EXECUTE or "
                     "EMERGENCY), one short line each",
    "message": "the human's message",
    "history": "the conversation so far, one line per message",
    "query_type": "the message's query type (1 structure, 2 preference, 3 temporary), or empty",
    "events": "what happened since the last judgement, one line per event",
    "places": "the kitchen's fixed places by kind, with their position ids (no contents)",
    "contents": "what lies on counters and in pots now, one line each",
    "plan": "the subtask graph, one short line per subtask (no priorities or edge costs)",
    "plan_steps": "the plan's steps, one short line per subtask, without statuses or "
                  "assignees (changes only with a revision)",
    "plan_status": "where the plan stands, one short line: the ids per status, who is on which",
    "graph_steps": "the subtask graph as in $graph, without statuses or assignees (changes "
                   "only with a revision)",
}
"""The variables every template may use, from the request's `Context`."""

STATIC_VARIABLES: frozenset[str] = frozenset({"kind", "layout", "schema", "places"})
"""Variables whose text stays the same for a kind through a trial. A template's *static
part* is its text before the first other variable (a partial using one counts as one);
it is rendered byte-identical on every call of that kind in a trial, so a backend can
keep it evaluated (the local backend's warm prefix). Prompts put it first."""

STRUCTURE_VARIABLES: frozenset[str] = frozenset({"plan_steps", "graph_steps", "recipe"})
"""Variables whose text changes only with a revision or a new order: the plan's steps
(ids, names, places, parents, notes) and the recipe. A template's *structure part* runs
from its static part to the first variable in neither set; it is byte-identical across
calls between two revisions, so a call whose plan did not change reads only what follows
it (statuses, the chefs, the message). Prompts put it right after the static part."""


class Messages(list):  # type: ignore[type-arg]
    """Rendered chat messages, knowing where their static part ends.

    ``static = (i, n)``: messages before ``i`` and the first ``n`` characters of message
    ``i`` are the static part (``None``: not known). A plain list to everything else.
    """

    static: tuple[int, int] | None = None
    structure: tuple[int, int] | None = None
    """Where the structure part ends, as ``static`` (the static part included)."""

    def __add__(self, more: list) -> Messages:  # type: ignore[override]
        """More messages after these (a retry's): the parts stay where they were."""
        out = Messages([*self, *more])
        out.static, out.structure = self.static, self.structure
        return out

    def static_text(self) -> str:
        """The static part as one string (roles and contents), for comparing calls."""
        return self._head(self.static)

    def structure_text(self) -> str:
        """The static and structure parts as one string, for comparing calls."""
        return self._head(self.structure)

    def _head(self, cut: tuple[int, int] | None) -> str:
        if cut is None:
            return ""
        i, n = cut
        parts = [f"[{m['role']}]\n{m['content']}" for m in self[:i]]
        if i < len(self):
            parts.append(f"[{self[i]['role']}]\n{self[i]['content'][:n]}")
        return "\n".join(parts)


class PromptSetError(HrtmlError):
    """A prompt set that cannot be used; the message names each file (and line) at fault."""

    def __init__(self, problems: list[str]) -> None:
        self.problems = problems
        super().__init__("bad prompt set: " + "; ".join(problems))


def template_name(kind: RequestKind, query_type: int | None = None) -> str:
    """The template used for a request of `kind` (revise picks one per query type)."""
    if kind == RequestKind.REVISE:
        return f"revise_graph_{query_type if query_type in (1, 2, 3) else 1}"
    return kind.value


@dataclass(frozen=True)
class Template:
    """One template file: its messages (role, text) in order."""

    name: str
    path: Path
    messages: tuple[tuple[str, string.Template], ...]

    @property
    def identifiers(self) -> set[str]:
        return {i for _, t in self.messages for i in t.get_identifiers()}

    def static_split(self, dynamic: set[str]) -> tuple[int, string.Template]:
        """Where the static part ends: the message holding the first `dynamic` variable and
        its text before that variable (the whole template when none is dynamic)."""
        for index, (_, text) in enumerate(self.messages):
            for m in string.Template.pattern.finditer(text.template):
                if (m.group("named") or m.group("braced")) in dynamic:
                    return index, string.Template(text.template[:m.start()])
        return len(self.messages), string.Template("")


@dataclass
class PromptSet:
    """A validated prompt set. `render(kind, context)` gives the chat messages of a request."""

    name: str
    path: Path
    templates: dict[str, Template]
    partials: dict[str, string.Template] = field(default_factory=dict)
    description: str = ""

    def template_for(self, kind: RequestKind, context: Context) -> Template:
        return self.templates[template_name(kind, context.query_type)]

    def variables(self, kind: RequestKind, context: Context) -> dict[str, str]:
        """Every variable of `VARIABLES` and every partial, as text, for this request."""
        values = context_variables(kind, context)
        for name, partial in self.partials.items():
            values[name] = partial.substitute(values).strip()
        return values

    def dynamic_names(self, steady: frozenset[str] = STATIC_VARIABLES) -> set[str]:
        """Variables and partials whose text may change between calls in a trial (with
        `steady`: the variables taken as not changing)."""
        dynamic = set(VARIABLES) - steady
        return dynamic | {name for name, partial in self.partials.items()
                          if set(partial.get_identifiers()) & dynamic}

    def render(self, kind: RequestKind, context: Context) -> Messages:
        values = self.variables(kind, context)
        template = self.template_for(kind, context)
        out = Messages({"role": role, "content": text.substitute(values).strip()}
                       for role, text in template.messages)
        out.static = _cut(out, template, self.dynamic_names(), values)
        out.structure = _cut(out, template,
                             self.dynamic_names(STATIC_VARIABLES | STRUCTURE_VARIABLES), values)
        return out

    def __call__(self, kind: RequestKind, context: Context) -> list[dict[str, str]]:
        return self.render(kind, context)


def _cut(out: Messages, template: Template, dynamic: set[str],
         values: dict[str, str]) -> tuple[int, int]:
    """Where the rendered text before the first `dynamic` variable ends (message, chars)."""
    index, head = template.static_split(dynamic)
    if index < len(out):
        prefix = head.substitute(values).lstrip()
        return index, len(prefix) if prefix.strip() else 0
    return index, 0


# ------------------------------------------------------------- loading ----

def load_prompt_set(path: str | Path, name: str | None = None) -> PromptSet:
    """Read and validate the prompt set in folder `path`; raises `PromptSetError`."""
    root = Path(path)
    if not root.is_dir():
        raise PromptSetError([f"{root}: not a folder (a prompt set is a folder of .txt files)"])
    problems: list[str] = []
    description = ""
    meta = root / "set.toml"
    if meta.exists():
        try:
            description = str(tomllib.loads(meta.read_text(encoding="utf-8"))
                              .get("description", ""))
        except tomllib.TOMLDecodeError as exc:
            problems.append(f"{meta}: {exc}")
    partials: dict[str, string.Template] = {}
    partial_files: dict[str, Path] = {}
    templates: dict[str, Template] = {}
    files = sorted(root.glob("*.txt"))
    for f in files:
        stem = f.stem
        if stem.startswith("_"):
            pname = stem[1:]
            if not pname.isidentifier():
                problems.append(f"{f}: a partial's name must be an identifier (got {pname!r})")
                continue
            if pname in VARIABLES:
                problems.append(f"{f}: partial ${pname} would hide the variable of that name")
                continue
            text = f.read_text(encoding="utf-8")
            problems += _check_text(f, text, set(VARIABLES), line_offset=0)
            partials[pname] = string.Template(text)
            partial_files[pname] = f
        elif stem not in TEMPLATE_NAMES:
            problems.append(f"{f}: unknown template {stem!r}; templates are "
                            f"{', '.join(TEMPLATE_NAMES)} (partials start with '_')")
    known = set(VARIABLES) | set(partials)
    for tname in TEMPLATE_NAMES:
        f = root / f"{tname}.txt"
        if not f.exists():
            problems.append(f"{f}: missing template {tname!r}")
            continue
        template, found = _parse_template(tname, f, known)
        problems += found
        if template is not None:
            templates[tname] = template
    if problems:
        raise PromptSetError(problems)
    return PromptSet(name=name or root.name, path=root, templates=templates, partials=partials,
                     description=description)


def _parse_template(name: str, path: Path, known: set[str]) -> tuple[Template | None, list[str]]:
    problems: list[str] = []
    text = path.read_text(encoding="utf-8")
    sections: list[tuple[str, int, list[str]]] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        m = _SECTION.match(line)
        if m:
            role = m.group(1)
            if role not in ROLES:
                problems.append(f"{path}:{lineno}: unknown section [{role}]; sections are "
                                + ", ".join(f"[{r}]" for r in ROLES))
            sections.append((role, lineno, []))
        elif sections:
            sections[-1][2].append(line)
        elif line.strip() and not line.lstrip().startswith("#"):
            problems.append(f"{path}:{lineno}: text before the first section "
                            "(start with a [system] or [user] line)")
    if not any(role == "user" for role, _, _ in sections):
        problems.append(f"{path}: no [user] section")
    messages = []
    for role, lineno, lines in sections:
        body = "\n".join(lines)
        if not body.strip():
            problems.append(f"{path}:{lineno}: the [{role}] section is empty")
        problems += _check_text(path, body, known, line_offset=lineno)
        messages.append((role, string.Template(body)))
    if problems:
        return None, problems
    return Template(name=name, path=path, messages=tuple(messages)), []


def _check_text(path: Path, text: str, known: set[str], line_offset: int) -> list[str]:
    """Undefined variables and stray `$` in one piece of template text, with line numbers."""
    problems = []
    for m in string.Template.pattern.finditer(text):
        lineno = text.count("\n", 0, m.start()) + 1 + line_offset
        ident = m.group("named") or m.group("braced")
        if m.group("invalid") is not None:
            problems.append(f"{path}:{lineno}: stray '$' (write $$ for a dollar sign, "
                            "$name or ${name} for a variable)")
        elif ident is not None and ident not in known:
            problems.append(f"{path}:{lineno}: undefined variable ${ident}; known: "
                            + ", ".join(sorted(known)))
    return problems


# ---------------------------------------------------------- resolving ----

def resolve_prompt_set(spec: str | Path | None, pm: HrtmlPluginManager) -> PromptSet:
    """A prompt set by registered name, or from a folder (anything that is a directory).

    ``None`` or ``""`` gives the registered ``default`` set. An unknown name that is not a
    folder is an error listing the registered names.
    """
    from hrtml_core.plugins import PluginError, require_manager

    if spec is not None and spec != "" and (isinstance(spec, Path) or Path(spec).is_dir()):
        return load_prompt_set(spec)
    name = DEFAULT_SET if spec is None or spec == "" else str(spec)
    reg = require_manager(pm, "resolve_prompt_set").registry("prompt_set")
    if name in reg:
        built = reg.get(name)()
        if not isinstance(built, PromptSet):
            raise PromptSetError([(f"prompt set {name!r} is not a PromptSet (got "
                                   f"{type(built).__name__}); build it with load_prompt_set")])
        return built
    if "/" in name or name.startswith("."):
        raise PromptSetError([f"{name}: no such folder"])
    raise PluginError(f"unknown prompt set {name!r}: not a folder, and the registered sets are "
                      + (", ".join(reg.names()) or "(none)"))


def make_renderer(prompt_set: PromptSet | str | Path | None = None,
                  pm: HrtmlPluginManager | None = None) -> Renderer:
    """The `render(kind, context) -> messages` function a `Reasoner` takes.

    A `PromptSet` needs nothing else; a name, a folder or None (the default set) is
    resolved with :func:`resolve_prompt_set`, which needs the plugin manager.
    """
    if isinstance(prompt_set, PromptSet):
        return prompt_set.render
    return resolve_prompt_set(prompt_set, pm).render  # type: ignore[arg-type]


__all__ = [
    "DEFAULT_SET",
    "STATIC_VARIABLES",
    "STRUCTURE_VARIABLES",
    "TEMPLATE_NAMES",
    "VARIABLES",
    "Messages",
    "PromptSet",
    "PromptSetError",
    "Template",
    "compact_line",
    "compact_schema",
    "context_variables",
    "load_prompt_set",
    "make_renderer",
    "resolve_prompt_set",
    "template_name",
]
