"""Reasoning calls: request kinds, contexts, response models, backends and the call path."""
