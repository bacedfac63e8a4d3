"""hrtml's built-in plugins: the folder `plugins/` on disk, the package `hrtml_plugins` when
installed (pyproject's package-dir maps one to the other; imports and tracebacks say
`hrtml_plugins`).

They register through the same pluggy hooks as third-party plugins (see docs/hooks.md):
`planners/`, `feedback_modes/`, `llm_backends/`, `humans/`. They import the core; the core
never imports them (it loads them by name, `hrtml_core.plugins.DEFAULT_PLUGINS`).
"""
