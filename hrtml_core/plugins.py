"""The plugin manager and the per-kind registries built from the ``register_<kind>`` hooks.

Built-ins (``DEFAULT_PLUGINS``) are imported and registered directly, exactly like
third-party plugins, which arrive through the ``hrtml`` entry-point group. A third-party
plugin that fails to load only produces a :class:`PluginWarning`, so one broken plugin
cannot take the CLI down. Nothing is built at import time, and there is no process-wide
manager: the entry point (``hrtml_core.cli.main``, a test, a script) builds one with
:func:`get_plugin_manager` and passes it down; registries are ``pm.registry(kind)``.
"""

from __future__ import annotations

import importlib
import importlib.metadata
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import pluggy

from hrtml_core import hookspecs
from hrtml_core.errors import HrtmlError

ENTRY_POINT_GROUP = "hrtml"
BUILT_IN = "built-in"

DEFAULT_PLUGINS: tuple[str, ...] = (
    # Only modules that actually implement a hook; add the others as they land.
    "hrtml_plugins.planners",
    "hrtml_plugins.llm_backends",
    "hrtml_plugins.feedback_modes",
    "hrtml_plugins.humans",
    "hrtml_plugins.envs",
    "hrtml_plugins.executors",
    "hrtml_prompts",
)

KINDS: dict[str, str] = {
    "feedback_mode": "register_feedback_modes",
    "planner": "register_planners",
    "llm_backend": "register_llm_backends",
    "prompt_set": "register_prompt_sets",
    "human_model": "register_human_models",
    "env": "register_envs",
    "executor": "register_executors",
}
"""Registry kind -> the hook that fills it."""

KINDS_WITH_OPTIONS: frozenset[str] = frozenset({"llm_backend"})
"""Kinds whose ``register(name, factory, **options)`` takes keyword options, kept on the entry
for the layer that reads them (llm_backend: ``hrtml_core.reasoning.backend.BackendClaims``)."""


class PluginError(HrtmlError):
    """A plugin problem the user must fix: a duplicate name, an unknown name or kind."""


class PluginWarning(UserWarning):
    """A third-party plugin was skipped (it failed to load or to register)."""


@dataclass(frozen=True)
class PluginEntry:
    """One registered name: what it is, who registered it, and how to build it."""

    kind: str
    name: str
    origin: str
    """``"built-in"`` or ``"<distribution> <version>"``."""
    factory: Callable[..., Any]
    plugin: str = ""
    """The pluggy name of the plugin that registered it (module or entry-point name)."""
    options: Mapping[str, Any] = field(default_factory=dict, hash=False)
    """The keyword options of its ``register`` call (only kinds in ``KINDS_WITH_OPTIONS``)."""

    @property
    def who(self) -> str:
        """Who registered it, for messages: ``<origin> (plugin '<name>')``."""
        return f"{self.origin} (plugin {self.plugin!r})" if self.plugin else self.origin


class Registry:
    """The names of one kind, filled by its hook; the host, not the plugins, owns it."""

    def __init__(self, kind: str) -> None:
        self.kind = kind
        self._entries: dict[str, PluginEntry] = {}

    def add(self, entry: PluginEntry) -> None:
        """Record ``entry``; a name already taken is an error naming both plugins."""
        old = self._entries.get(entry.name)
        if old is not None:
            raise PluginError(
                f"{self.kind} {entry.name!r} is registered twice: by {old.who} "
                f"and by {entry.who}"
            )
        self._entries[entry.name] = entry

    def get(self, name: str) -> Callable[..., Any]:
        """The factory registered as ``name``; an unknown name lists the known ones."""
        entry = self._entries.get(name)
        if entry is None:
            known = ", ".join(sorted(self._entries)) or "(none registered)"
            raise PluginError(f"unknown {self.kind} {name!r}; known {self.kind}s: {known}")
        return entry.factory

    def names(self) -> list[str]:
        """Registered names, sorted."""
        return sorted(self._entries)

    def entries(self) -> list[PluginEntry]:
        """Registered entries, sorted by name."""
        return [self._entries[n] for n in self.names()]

    def in_registration_order(self) -> list[PluginEntry]:
        """Registered entries as they were registered: built-ins first, in their order."""
        return list(self._entries.values())

    def __contains__(self, name: object) -> bool:
        return name in self._entries

    def __len__(self) -> int:
        return len(self._entries)


class HrtmlPluginManager(pluggy.PluginManager):
    """A pluggy manager that remembers where each plugin came from and caches registries.

    The cache lives on the manager (not in a global) so each test can build its own manager;
    registering or unregistering a plugin drops it.
    """

    def __init__(self) -> None:
        super().__init__("hrtml")
        self.add_hookspecs(hookspecs)
        self.origins: dict[str, str] = {}
        self._registries: dict[str, Registry] = {}
        self.entry_points_loaded = False
        """Whether installed plugins were loaded (worker processes build theirs alike)."""

    def register(
        self, plugin: object, name: str | None = None, *, origin: str | None = None
    ) -> str | None:
        """Register ``plugin``; ``origin`` defaults to built-in or the plugin's module name."""
        plugin_name = super().register(plugin, name)
        if plugin_name is not None:
            self.origins[plugin_name] = origin or _default_origin(plugin, plugin_name)
            self._registries.clear()
        return plugin_name

    def unregister(self, plugin: object | None = None, name: str | None = None) -> Any:
        result = super().unregister(plugin, name)
        self._registries.clear()
        return result

    def origin(self, plugin_name: str) -> str:
        """Where the plugin registered as ``plugin_name`` came from."""
        return self.origins.get(plugin_name, plugin_name)

    def registry(self, kind: str) -> Registry:
        """The registry of ``kind`` (``"planner"``, ...), built once and cached here."""
        if kind not in KINDS:
            raise PluginError(f"unknown plugin kind {kind!r}; known kinds: {', '.join(KINDS)}")
        if kind not in self._registries:
            self._registries[kind] = _build_registry(self, kind)
        return self._registries[kind]

    def all_entries(self) -> list[PluginEntry]:
        """Every registered entry of every kind, in ``KINDS`` order then by name."""
        return [entry for kind in KINDS for entry in self.registry(kind).entries()]


def get_plugin_manager(load_entry_points: bool = True) -> HrtmlPluginManager:
    """A new manager with the built-ins and (unless told not to) the installed plugins.

    A broken built-in is our bug and raises; a broken third-party plugin is skipped with a
    :class:`PluginWarning` naming the entry point and the error.
    """
    pm = HrtmlPluginManager()
    for module_name in DEFAULT_PLUGINS:
        pm.register(importlib.import_module(module_name), name=module_name, origin=BUILT_IN)
        _check_hook_names(pm, module_name)
    if load_entry_points:
        _load_entry_points(pm)
        pm.entry_points_loaded = True
    return pm


def _load_entry_points(pm: HrtmlPluginManager) -> None:
    for ep in importlib.metadata.entry_points(group=ENTRY_POINT_GROUP):
        dist = getattr(ep, "dist", None)
        origin = f"{dist.name} {dist.version}" if dist is not None else f"entry point {ep.name}"
        registered = False
        try:
            plugin = ep.load()
            if pm.is_registered(plugin):  # the same module under two entry points
                continue
            if pm.has_plugin(ep.name):
                raise PluginError(f"a plugin named {ep.name!r} is already registered")
            registered = pm.register(plugin, name=ep.name, origin=origin) is not None
            _check_hook_names(pm, ep.name)
        except Exception as exc:  # noqa: BLE001 - any failure in a plugin must not stop us
            if registered:
                pm.unregister(name=ep.name)
            _warn(f"hrtml plugin {ep.name!r} ({origin}, {ep.value}) was skipped: "
                  f"{type(exc).__name__}: {exc}")


def _check_hook_names(pm: HrtmlPluginManager, plugin_name: str) -> None:
    """Refuse hooks with no spec: a misspelt hook name would otherwise do nothing, silently."""
    plugin = pm.get_plugin(plugin_name)
    unknown = sorted(
        caller.name
        for caller in pm.get_hookcallers(plugin) or []
        if caller.spec is None
        and any(i.plugin is plugin and not i.optionalhook for i in caller.get_hookimpls())
    )
    if unknown:
        known = ", ".join(sorted(KINDS.values()) + ["register_commands"])
        raise PluginError(
            f"plugin {plugin_name!r} ({pm.origin(plugin_name)}) implements unknown hook(s) "
            f"{', '.join(unknown)}; known hooks: {known}"
        )


def require_manager(pm: HrtmlPluginManager | None, what: str) -> HrtmlPluginManager:
    """``pm`` itself; ``None`` is a TypeError: ``what`` must be handed the plugin manager.

    There is no process-wide manager to fall back on: the entry point (``hrtml_core.cli.main``,
    a test, a script) builds one with :func:`get_plugin_manager` and passes it down.
    """
    if pm is None:
        raise TypeError(f"{what} needs the plugin manager (pm): build it once with "
                        "hrtml_core.plugins.get_plugin_manager() and pass it down")
    return pm


def _build_registry(pm: HrtmlPluginManager, kind: str) -> Registry:
    """Call each implementation of the kind's hook with a ``register`` that knows its origin.

    Implementations are called one by one, in registration order (built-ins first), rather
    than through ``pm.hook`` so every name is attributed to the plugin that registered it;
    wrappers make no sense for registration and are ignored.
    """
    reg = Registry(kind)
    for impl in getattr(pm.hook, KINDS[kind]).get_hookimpls():
        if impl.hookwrapper or impl.wrapper:
            continue
        origin = pm.origin(impl.plugin_name)
        added: list[str] = []
        register = _registrar(reg, origin, impl.plugin_name, added)
        try:
            impl.function(**{arg: register for arg in impl.argnames})
        except PluginError:
            raise
        except Exception as exc:
            if origin == BUILT_IN:
                raise
            for name in added:  # drop the half-registered plugin, keep the rest
                reg._entries.pop(name, None)
            _warn(f"hrtml plugin {impl.plugin_name!r} ({origin}) failed in {KINDS[kind]} "
                  f"and was skipped: {type(exc).__name__}: {exc}")
    return reg


def _registrar(
    reg: Registry, origin: str, plugin: str, added: list[str]
) -> hookspecs.Register:
    """The ``register(name, factory, **options)`` handed to one plugin's hook implementation."""

    def register(name: str, factory: Callable[..., Any], **options: Any) -> None:
        who = f"{origin} (plugin {plugin!r})"
        if not isinstance(name, str) or not name:
            raise PluginError(f"{reg.kind} names must be non-empty strings: got {name!r} "
                              f"from {who}")
        if not callable(factory):
            raise PluginError(f"{reg.kind} {name!r} from {who}: the factory must be a class "
                              f"or callable, got {factory!r}")
        if options and reg.kind not in KINDS_WITH_OPTIONS:
            raise PluginError(f"{reg.kind} {name!r} from {who}: register() takes no options "
                              f"for this kind, got {', '.join(sorted(options))}")
        reg.add(PluginEntry(reg.kind, name, origin, factory, plugin, dict(options)))
        added.append(name)

    return register


def _default_origin(plugin: object, plugin_name: str) -> str:
    if plugin_name in DEFAULT_PLUGINS:
        return BUILT_IN
    module = getattr(plugin, "__name__", None) or type(plugin).__module__
    return str(module)


def _warn(message: str) -> None:
    warnings.warn(message, PluginWarning, stacklevel=3)
