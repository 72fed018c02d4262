"""Sphinx configuration of deeprl's documentation site: `pip install -e ".[docs]"`, then
`sphinx-build -W -n docs docs/_build` (what .ci/run runs: any warning fails the build, a broken link,
an unknown reference or a page in no table of contents among them).

Sphinx, as Stable-Baselines3's and TorchRL's docs: it is maintained for the long run (Material for
MkDocs 9.8.2 prints its own end of life, May 2027, in every build), MyST lets the pages be
Markdown as the README is, autodoc renders each module's docstrings so an algorithm's page follows its
code, and its strict mode checks every internal link and reference."""

import dataclasses
import importlib
import re

from deeprl.config.keys import key_defaults, key_docs, key_rules

project = "deeprl"
extensions = ["myst_parser", "sphinx.ext.autodoc", "sphinx.ext.mathjax"]
source_suffix = {".md": "markdown"}
exclude_patterns = ["_build"]
html_theme = "furo"
html_title = "deeprl"
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3  # [text](page.md#a-heading) links to headings, checked like the pages
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the signatures name torch's and TorchRL's types, which this site does not document
# References into libraries this site does not document (deeprl's docstrings name them by module)
nitpick_ignore_regex = [(r"py:.*", r"(torch|torchrl|tensordict|omegaconf|numpy|gymnasium|hydra|optuna|ray)(\..*)?")]

# A page's `<!-- keys MODULE:CLASS PREFIX -->` line becomes the table of that key dataclass's keys (name,
# default, allowed values, doc), read from the code: a page shows each key as its one definition says
# (deeprl/config/keys.py), never a copy. autodoc shows a dataclass's fields, not the rule and the doc
# their metadata holds.
MARKER = re.compile(r"^<!-- keys (?P<module>[\w.]+):(?P<name>\w+) ?(?P<prefix>[\w.]*) -->$", re.M)


def _flat(defaults: dict, keys: dict, prefix: str = "") -> dict:
    """The defaults under dotted names; a nested dataclass's keys each, a mapping key (``env.kwargs``) one value."""
    out = {}
    for name, value in defaults.items():
        nested = isinstance(value, dict) and f"{prefix}{name}" not in keys
        out.update(_flat(value, keys, f"{prefix}{name}.") if nested else {f"{prefix}{name}": value})
    return out


def _as_given(value) -> str:
    """A default as the command line writes it (true, null), not as Python prints it."""
    if value is None:
        return "null"
    return str(value).lower() if isinstance(value, bool) else str(value)


def keys_table(config: type, prefix: str) -> str:
    assert dataclasses.is_dataclass(config), f"{config!r} is not a key dataclass"
    rules, docs = key_rules(config), key_docs(config)
    defaults = _flat(key_defaults(config), rules)
    rows = [f"| `{prefix}{name}` | `{_as_given(defaults[name])}` | {rules[name].describe()} | {docs[name].replace('|', '/')} |" for name in rules]
    return "| key | default | allowed | what it does |\n|---|---|---|---|\n" + "\n".join(rows)


def _keys_tables(app, docname, source):
    def table(match):
        config = getattr(importlib.import_module(match["module"]), match["name"])
        return keys_table(config, match["prefix"] + "." if match["prefix"] else "")

    source[0] = MARKER.sub(table, source[0])


def setup(app):
    app.connect("source-read", _keys_tables)
