"""The package list, computed from the folders so a new subpackage is never left out.

Three import roots come from three folders: `hrtml_core/`, `plugins/` (installed as
`hrtml_plugins`) and `prompts/` (installed as `hrtml_prompts`). Data folders (prompt
sets, the web page's static files) are namespace packages, so their files ship as package
data; which files count as data is declared once, in pyproject.toml.
"""

from setuptools import find_namespace_packages, setup

ROOTS = {"hrtml_core": "hrtml_core", "hrtml_plugins": "plugins", "hrtml_prompts": "prompts"}

packages = []
for name, folder in ROOTS.items():
    found = find_namespace_packages(where=folder, exclude=["*__pycache__*"])
    packages += [name, *(f"{name}.{sub}" for sub in found)]

setup(package_dir=ROOTS, packages=packages)
