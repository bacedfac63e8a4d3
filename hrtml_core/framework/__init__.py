"""The framework: Coordinator, Manager, robot agent, session (they use plugins through protocols)."""
