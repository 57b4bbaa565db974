"""Render a plan's template context into C files: ``generate(plan) -> {path: text}``.

Templates live in ``templates/<target>/`` with a ``target.toml`` manifest (which template makes
the main file, which the further chunk files, which runtime sources to link).  The jinja2
environment uses `StrictUndefined`, so a misspelled context key fails loudly (and in the test
suite, which renders every target against a minimal plan), never as silently empty C.
Rendering is deterministic: the same plan gives byte-identical files.
"""

from __future__ import annotations

import functools
import gc
import tomllib
from pathlib import Path
from typing import Any

import jinja2

from hlc.codegen.context import CodegenOptions, build_context
from hlc.ir.plan import SimPlan

TEMPLATES = Path(__file__).resolve().parent / "templates"


@functools.lru_cache(maxsize=None)
def target_manifest(target: str = "exe") -> dict[str, Any]:
    """The parsed ``target.toml`` of a target."""
    return tomllib.loads((TEMPLATES / target / "target.toml").read_text())


@functools.lru_cache(maxsize=None)
def environment(target: str = "exe") -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(TEMPLATES / target)),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render(context: dict[str, Any], target: str = "exe") -> dict[str, str]:
    """Render a context from `build_context` into {relative path: C text}."""
    manifest = target_manifest(target)
    env = environment(target)
    out: dict[str, str] = {}
    for file in context["files"]:
        spec = manifest["main"] if file["index"] == 0 else manifest["parts"]
        path = spec["output"].format(index=file["index"])
        out[path] = env.get_template(spec["template"]).render(**context, file=file)
    return out


def generate(plan: SimPlan, options: CodegenOptions | None = None,
             target: str = "exe") -> dict[str, str]:
    """The C files of `plan` for `target`: {relative path: text}, main file first.

    The cyclic garbage collector is paused meanwhile (codegen builds millions of small
    acyclic objects; measured 20-25 % of its time at N = 1,000 chain segments)."""
    enabled = gc.isenabled()
    gc.disable()
    try:
        return render(build_context(plan, options), target)
    finally:
        if enabled:
            gc.enable()
