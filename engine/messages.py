"""Messages a user reads (errors, warnings), in English with a stable code.

A ``Message`` *is* the English sentence (a ``str``: the command line, logs and
tests use it as before) and also carries the stable ``code`` it was made under,
its English ``template`` and the ``params`` that filled it, so a front end can
say the same thing in another language from ``code`` and ``params``
(``app/engine_text.py`` holds the editor's Japanese). A parameter may itself be
a ``Message`` (a reason inside a sentence); a front end translates it too.

Templates use ``{name}`` or ``{name:spec}`` (Python's format spec) and are
filled in one pass: a ``{x}`` inside a parameter, e.g. in a file name, is never
filled again.
"""
from __future__ import annotations

import re

_PLACEHOLDER = re.compile(r"\{\{|\}\}|\{(\w+)(?::([^{}]*))?\}")


def format_text(template: str, **args) -> str:
    """Fill ``{name}`` / ``{name:spec}`` in one pass (``{{`` and ``}}`` are literal
    braces). An unknown name is left as written rather than raising, so a
    translation with a mistyped placeholder shows it instead of failing."""

    def fill(m: re.Match) -> str:
        whole, name, spec = m.group(0), m.group(1), m.group(2)
        if name is None:
            return whole[0]
        if name not in args:
            return whole
        value = args[name]
        return format(value, spec) if spec else str(value)

    return _PLACEHOLDER.sub(fill, template)


def placeholders(template: str) -> set[str]:
    """The names a template's placeholders use."""
    return {m.group(1) for m in _PLACEHOLDER.finditer(template) if m.group(1)}


class Message(str):
    """An English sentence with its ``code``, ``template`` and ``params``."""

    code: str
    template: str
    params: dict

    def __new__(cls, code: str, template: str, **params):
        missing = placeholders(template) - params.keys()
        if missing:
            raise KeyError(f"message {code}: no value for {sorted(missing)}")
        self = super().__new__(cls, format_text(template, **params))
        self.code, self.template, self.params = code, template, params
        return self

    def __reduce__(self):  # a process pool hands messages back whole
        return (_rebuild, (self.code, self.template, self.params))


def _rebuild(code, template, params):
    return Message(code, template, **params)


def message_from_parts(code: str, template: str, params: dict) -> Message:
    """A message sent as its parts (a child process's progress line, say) made whole again."""
    return _rebuild(code, template, params)


def message_to_json(m):
    """A ``Message`` (its parameters maybe messages too) as plain JSON, for a child process's
    progress line or a library's stored notes; other values as they are."""
    if isinstance(m, Message):
        return {"code": m.code, "template": m.template, "params": {k: message_to_json(v) for k, v in m.params.items()}}
    return m


def message_from_json(m):
    """``message_to_json``'s output made a ``Message`` again; other values as they are."""
    if isinstance(m, dict) and {"code", "template", "params"} <= m.keys():
        return message_from_parts(m["code"], m["template"], {k: message_from_json(v) for k, v in m["params"].items()})
    return m


msg = Message
