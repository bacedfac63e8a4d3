"""A deliberately broken plugin module: the host must survive importing it."""

raise ImportError("hrtml_example_plugin.broken is broken on purpose (test fixture)")
