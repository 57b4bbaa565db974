"""The source-level build cache (hlc/codegen/source_cache.py, `hlc.driver.build_model`).

A rebuild of an unchanged model is served without the front end, passes or codegen; every
change it depends on is a miss: an edit of the model file or of a library file it uses, a new
file that shadows a class or adds a package member, another option, another hlc.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hlc import driver
from hlc.codegen import CodegenOptions
from hlc.codegen import source_cache as sc
from hlc.diagnostics import Diagnostic, Span

pytestmark = pytest.mark.sundials

DECAY = """within P;
model Decay "x' = -k x"
  parameter Real k = {k};
  Real x(start = 1, fixed = true);
equation
  der(x) = -k*x;
end Decay;
"""
MODEL = """model M
  P.Decay d;
end M;
"""


@pytest.fixture
def setup(tmp_path):
    """A model file, two library folders (A first on the path, empty; B holds package P)."""
    a, b = tmp_path / "A", tmp_path / "B"
    (b / "P").mkdir(parents=True)
    a.mkdir()
    (b / "P" / "package.hlm").write_text("package P\nend P;\n")
    (b / "P" / "Decay.hlm").write_text(DECAY.format(k=2))
    model = tmp_path / "M.hlm"
    model.write_text(MODEL)
    cache = tmp_path / "cache"

    def build(**kw):
        kw.setdefault("cache_root", cache)
        return driver.build_model(model, None, [a, b], **kw)
    return build, model, a, b


def test_unchanged_model_is_served_without_the_pipeline(setup, monkeypatch):
    build, *_ = setup
    first = build()
    assert not first.source_hit and first.artifacts is not None
    monkeypatch.setattr(driver, "plan_model", lambda *a, **k: pytest.fail("pipeline ran"))
    again = build()
    assert again.source_hit and again.build.cached and again.artifacts is None
    assert again.name == first.name == "M"
    assert again.build.exe == first.build.exe and again.build.exe.is_file()
    assert again.build.shared == first.build.shared


def test_edit_of_the_model_file_is_a_miss(setup):
    build, model, *_ = setup
    first = build()
    model.write_text(MODEL.replace("P.Decay d;", "P.Decay d(k = 3);"))
    again = build()
    assert not again.source_hit and again.build.key != first.build.key
    assert build().source_hit


def test_edit_of_a_used_library_file_is_a_miss(setup):
    build, _, _, b = setup
    first = build()
    (b / "P" / "Decay.hlm").write_text(DECAY.format(k=5))
    again = build()
    assert not again.source_hit and again.build.key != first.build.key
    # a comment-only edit: the pipeline runs again (same C, so the C build is a hit)
    (b / "P" / "Decay.hlm").write_text(DECAY.format(k=5) + "// note\n")
    third = build()
    assert not third.source_hit and third.build.cached and third.build.key == again.build.key


def test_a_new_shadowing_file_is_a_miss(setup):
    build, _, a, _ = setup
    build()
    assert build().source_hit
    (a / "P.hlm").write_text("package P\n  model Decay\n    Real x(start = 1, fixed = true);\n"
                             "  equation\n    der(x) = -x;\n  end Decay;\nend P;\n")
    again = build()
    assert not again.source_hit


def test_a_folder_that_becomes_a_package_is_a_miss(setup):
    build, _, a, _ = setup
    (a / "P").mkdir()  # not a package yet: no package.hlm
    build()
    assert build().source_hit
    (a / "P" / "package.hlm").write_text("package P\n  model Decay\n    Real x(start = 1, "
                                         "fixed = true);\n  equation\n    der(x) = -x;\n"
                                         "  end Decay;\nend P;\n")
    assert not build().source_hit


def test_a_new_member_of_a_used_package_is_a_miss(setup):
    build, _, _, b = setup
    build()
    (b / "P" / "Other.hlm").write_text("within P;\nmodel Other\nend Other;\n")
    assert not build().source_hit
    assert build().source_hit


def test_unrelated_files_do_not_invalidate(setup, tmp_path):
    build, *_ = setup
    build()
    (tmp_path / "notes.txt").write_text("x")
    assert build().source_hit


def test_changed_options_are_misses(setup):
    build, *_ = setup
    build()
    assert not build(options=CodegenOptions(max_function_stmts=50)).source_hit
    assert build(options=CodegenOptions(max_function_stmts=50)).source_hit
    assert not build(extra_cflags=("-Wall",)).source_hit
    assert build().source_hit


def test_keep_c_runs_the_pipeline(setup, tmp_path):
    build, *_ = setup
    build()
    out = build(keep_c=tmp_path / "c")
    assert not out.source_hit and (tmp_path / "c" / "model.c").is_file()


def test_changed_hlc_sources_are_a_miss(setup, monkeypatch):
    build, *_ = setup
    build()
    monkeypatch.setattr(sc, "_generator", "another hlc")
    assert not build().source_hit


def test_generator_digest_covers_hlc_and_runtime_sources(tmp_path, monkeypatch):
    repo = tmp_path / "repo"
    (repo / "hlc" / "codegen").mkdir(parents=True)
    (repo / "runtime" / "src").mkdir(parents=True)
    (repo / "runtime" / "include").mkdir()
    (repo / "hlc" / "a.py").write_text("x = 1\n")
    (repo / "runtime" / "src" / "s.c").write_text("int s;\n")
    monkeypatch.setattr(sc, "HLC_DIR", repo / "hlc")
    monkeypatch.setattr(sc, "REPO", repo)
    digests = []
    for change in (lambda: None,
                   lambda: (repo / "hlc" / "a.py").write_text("x = 2\n"),
                   lambda: (repo / "hlc" / "codegen" / "t.j2").write_text("{{ x }}"),
                   lambda: (repo / "runtime" / "src" / "s.c").write_text("int t;\n")):
        change()
        monkeypatch.setattr(sc, "_generator", None)
        digests.append(sc.generator_digest())
    assert len(set(digests)) == len(digests)


def test_a_removed_artifact_is_a_miss(setup):
    build, *_ = setup
    first = build()
    first.build.exe.unlink()
    assert not build().source_hit


def test_sources_changed_during_the_build_are_not_recorded(setup, monkeypatch):
    build, _, _, b = setup
    real = driver.plan_model

    def plan_then_edit(*args, **kw):
        art = real(*args, **kw)
        (b / "P" / "Decay.hlm").write_text(DECAY.format(k=7))  # after the parser read it
        return art
    monkeypatch.setattr(driver, "plan_model", plan_then_edit)
    build()
    monkeypatch.setattr(driver, "plan_model", real)
    assert not build().source_hit  # no record was stored for the stale sources


def test_warnings_survive_the_round_trip():
    d = Diagnostic("E208", "a message", Span("x.hlm", 1, 2, 1, 5), ("n",), "h", "warning")
    assert sc.load_diagnostic(sc.dump_diagnostic(d)) == d
    g = Diagnostic("E208", "m", None)
    assert sc.load_diagnostic(sc.dump_diagnostic(g)) == g
