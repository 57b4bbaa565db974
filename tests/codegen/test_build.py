"""The build: cache keys, hits, locks and markers, and toolchain errors as diagnostics."""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

import pytest

import handplans as plans
from hlc.codegen import build_files, build_plan, generate
from hlc.codegen import build as build_mod
from hlc.codegen.cache import digest, entry_dir, locked_entry
from hlc.diagnostics import HlcError

from handplans import WARN


def code_of(exc: pytest.ExceptionInfo) -> str:
    return exc.value.diagnostics[0].code


@pytest.mark.sundials
def test_rebuild_of_an_unchanged_plan_is_a_cache_hit(toolchain, cache_root, tmp_path):
    first = build_plan(plans.linear_block(), extra_cflags=WARN, cache_root=cache_root,
                       keep_c=tmp_path / "c")
    second = build_plan(plans.linear_block(), extra_cflags=WARN, cache_root=cache_root)
    assert second.cached and second.key == first.key and second.exe == first.exe
    assert second.seconds < 0.5
    assert (first.dir / ".ready").is_file() and not (first.dir / "src").exists()
    assert first.dir.parent.name == first.key[:2] and first.dir.parent.parent == cache_root
    assert sorted(p.name for p in (tmp_path / "c").iterdir()) == ["model.c"]
    # a different plan, or different flags, is a different entry
    other = build_plan(plans.linear_block(), cache_root=cache_root)
    assert other.key != first.key


@pytest.mark.sundials
def test_failed_builds_report_e602_and_are_retried(toolchain, cache_root):
    files = {"model.c": '#include "hlc_rt.h"\nint broken(void) { return undefined_thing; }\n'}
    with pytest.raises(HlcError) as info:
        build_files(files, cache_root=cache_root)
    assert code_of(info) == "E602"
    diag = info.value.diagnostics[0]
    assert "undefined_thing" in "\n".join(diag.notes)
    failed = next(cache_root.rglob(".failed"))
    assert not (failed.parent / ".lock").exists()
    mtime = failed.stat().st_mtime_ns
    time.sleep(0.01)
    with pytest.raises(HlcError):  # retried (not waited on), fails the same way
        build_files(files, cache_root=cache_root)
    assert failed.stat().st_mtime_ns != mtime


def test_stale_lock_of_a_dead_process_is_broken(tmp_path):
    key = digest(["stale"])
    path = entry_dir(key, tmp_path)
    path.mkdir(parents=True)
    dead = subprocess.Popen(["true"])
    dead.wait()
    (path / ".lock").write_text(f"{dead.pid} {os.uname().nodename}\n")
    with locked_entry(key, root=tmp_path, timeout=5) as entry:
        assert not entry.hit
        entry.mark_ready("ok")
    with locked_entry(key, root=tmp_path, timeout=5) as entry:
        assert entry.hit


def test_a_relative_cache_root_gives_absolute_entries(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    path = entry_dir(digest(["relative"]), Path("cache"))
    assert path.is_absolute() and path.is_relative_to(tmp_path / "cache")
    monkeypatch.setenv("XDG_CACHE_HOME", "xdg")
    assert entry_dir(digest(["relative"])).is_relative_to(tmp_path / "xdg" / "hlc" / "build")


def test_a_live_lock_times_out_with_e605(tmp_path):
    key = digest(["busy"])
    path = entry_dir(key, tmp_path)
    path.mkdir(parents=True)
    (path / ".lock").write_text(f"{os.getpid()} {os.uname().nodename}\n")
    with pytest.raises(HlcError) as info:
        with locked_entry(key, root=tmp_path, timeout=0.3, poll=0.05):
            pass
    assert code_of(info) == "E605" and str(path) in info.value.diagnostics[0].help


def test_missing_compiler_is_e601():
    with pytest.raises(HlcError) as info:
        build_mod.find_toolchain("hlc-no-such-cc")
    assert code_of(info) == "E601"


def test_missing_sundials_is_e603(tmp_path, monkeypatch):
    bad = tmp_path / "sundials.json"
    bad.write_text(json.dumps({"include_dirs": [str(tmp_path / "nope")], "static_libs": []}))
    monkeypatch.setenv("HLC_SUNDIALS_JSON", str(bad))
    monkeypatch.setattr(build_mod, "_TOOLCHAINS", {})
    with pytest.raises(HlcError) as info:
        build_mod.find_toolchain()
    assert code_of(info) == "E603" and "make bootstrap" in info.value.diagnostics[0].help


@pytest.mark.sundials
def test_generated_files_compile_in_parallel(toolchain, cache_root):
    from hlc.codegen import CodegenOptions
    files = generate(plans.chain(30), CodegenOptions(max_function_stmts=50, max_file_stmts=200))
    assert len(files) > 2
    result = build_files(files, extra_cflags=WARN, cache_root=cache_root)
    assert result.exe.is_file() and result.shared.is_file()
    assert result.log.count(" -c ") >= len(files)
    nm = subprocess.run(["nm", "-D", "--defined-only", str(result.shared)], capture_output=True,
                        text=True).stdout
    assert " hlc_model_entry" in nm and " hlc_simulate" in nm
    assert "hlcg_" not in nm and "CVode" not in nm  # chunk functions and SUNDIALS stay hidden
