"""The source-level build cache: an unchanged model is served without running the pipeline.

`hlc.codegen.cache` keys artifacts by the generated C, so a rebuild still pays for the front
end, the passes and code generation (10 s at N = 1,000 chain segments) before it finds out that
nothing changed.  This cache sits in front of it:

* key (`source_key`): the hlc generator (every source file of the `hlc` package, its templates
  and grammar, the runtime sources and headers), the options (model name, library folders,
  target, `CodegenOptions`, extra C flags) and the toolchain (compiler identity, SUNDIALS
  record), plus the absolute path of the model file;
* record (`<cache>/src/<key[:2]>/<key>.json`, written after a successful build): the sha256 of
  every .hlm / package.order file the model resolution read, the listings of every folder it
  searched or loaded (so a new file that would shadow or add a class is noticed), the key of
  the artifact entry, the model's name and its warnings;
* lookup (`lookup`): a hit only if every recorded file still has its hash, every recorded
  listing is unchanged and the artifact entry is still complete.  Anything else is a miss and
  the normal build runs (and rewrites the record).

This module imports nothing heavy (no lark, symengine, jinja2): a hit costs file hashing only.
"""

from __future__ import annotations

import hashlib
import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable

FORMAT = "hlc-source-cache-1"
HLC_DIR = Path(__file__).resolve().parents[1]
REPO = HLC_DIR.parent
_GENERATOR_SUFFIXES = (".py", ".lark", ".j2", ".toml")
_generator: str | None = None


def generator_digest() -> str:
    """sha256 over the hlc package's sources and the C runtime (memoized per process)."""
    global _generator
    if _generator is None:
        h = hashlib.sha256()
        files = [p for p in HLC_DIR.rglob("*") if p.suffix in _GENERATOR_SUFFIXES
                 and "__pycache__" not in p.parts]
        runtime = REPO / "runtime"
        files += [p for sub in ("src", "include") for p in (runtime / sub).rglob("*")
                  if p.is_file()]
        for p in sorted(files):
            data = p.read_bytes()
            name = str(p.relative_to(REPO)).encode()
            h.update(len(name).to_bytes(8, "little") + name)
            h.update(len(data).to_bytes(8, "little") + data)
        _generator = h.hexdigest()
    return _generator


def _file_hash(path: Path) -> str | None:
    try:
        return hashlib.sha256(path.read_bytes()).hexdigest()
    except OSError:
        return None


def _listing(folder: Path) -> list[str] | None:
    """Entries of a folder; sub-folders marked ``/``, package folders ``/P`` (a folder that
    gains a package.hlm becomes a class)."""
    try:
        names = sorted(os.listdir(folder))
    except OSError:
        return None
    out = []
    for n in names:
        p = folder / n
        if p.is_dir():
            n += "/P" if (p / "package.hlm").is_file() else "/"
        out.append(n)
    return out


def listings_of(lib_dirs: Iterable[Path]) -> dict[str, list[str] | None]:
    """The listings of the library-path folders (absolute paths)."""
    return {str(Path(d).resolve()): _listing(Path(d).resolve()) for d in lib_dirs}


@dataclass
class SourceRecord:
    """What the model resolution depended on: file hashes and folder listings."""

    files: dict[str, str | None]
    listings: dict[str, list[str] | None]

    @staticmethod
    def of_library(user_file: Path, lib_dirs: Iterable[Path], roots: Iterable[str],
                   before: dict[str, list[str] | None]) -> "SourceRecord | None":
        """The record of a pipeline run, taken after it: the user file, the listing of every
        folder of the library path, and the files and listings of every top-level library
        class that was loaded (`roots`, found the way `Library._load_package` finds them: the
        first folder that has one).  `before` holds the library-path listings taken before
        the run (`listings_of`).

        None if the files changed while the pipeline ran: a listing differs from `before`, or
        a recorded .hlm file's text is not the text the parser read (hlc.diagnostics.SOURCES),
        or a package folder holds a .hlm file the parser never read.  Then nothing is stored,
        so a record never claims sources that the artifacts were not built from.
        """
        from hlc.diagnostics import SOURCES
        parsed = {str(Path(k).resolve()): v for k, v in list(SOURCES.texts.items())
                  if not k.startswith("<")}
        dirs = [Path(d).resolve() for d in lib_dirs]
        files: dict[str, str | None] = {}
        listings = listings_of(dirs)
        if listings != before:
            return None
        ok = True

        def hlm(p: Path) -> None:
            nonlocal ok
            try:
                data = p.read_bytes()
            except OSError:
                ok = False
                return
            files[str(p)] = hashlib.sha256(data).hexdigest()
            text = data.decode("utf-8", "replace").removeprefix("\ufeff")
            ok = ok and parsed.get(str(p)) == text

        def package(folder: Path) -> None:
            nonlocal ok
            listings[str(folder)] = _listing(folder)
            for p in sorted(folder.iterdir()):
                if p.is_dir():
                    if (p / "package.hlm").is_file():
                        package(p)
                elif p.suffix == ".hlm":
                    hlm(p)
                elif p.name == "package.order":
                    files[str(p)] = _file_hash(p)

        hlm(Path(user_file).resolve())
        for ident in sorted(set(roots)):
            for d in dirs:
                folder, single = d / ident, d / f"{ident}.hlm"
                if (folder / "package.hlm").is_file():
                    package(folder)
                    break
                if single.is_file():
                    hlm(single)
                    break
        return SourceRecord(files, listings) if ok else None

    def unchanged(self) -> bool:
        for path, listing in self.listings.items():
            if _listing(Path(path)) != listing:
                return False
        for path, digest in self.files.items():
            if _file_hash(Path(path)) != digest:
                return False
        return True


def source_key(path: Path, model: str | None, lib_dirs: Iterable[Path], *, target: str,
               options: Any, extra_cflags: tuple[str, ...], toolchain: Any) -> str:
    """The lookup key: generator, options and toolchain (see the module docstring)."""
    from hlc import __version__
    from hlc.codegen.cache import digest
    parts = [FORMAT, __version__, generator_digest(), str(Path(path).resolve()), model or "",
             "\0".join(str(Path(d).resolve()) for d in lib_dirs), target, repr(options),
             "\0".join(extra_cflags), toolchain.identity,
             json.dumps(toolchain.sundials, sort_keys=True), str(toolchain.runtime)]
    return digest(parts)


def _record_path(key: str, root: Path) -> Path:
    return root / "src" / key[:2] / f"{key}.json"


@dataclass
class Hit:
    """A served build: the artifact entry and what the pipeline would have reported."""

    name: str
    build_key: str
    dir: Path
    warnings: list[dict]


def lookup(key: str, root: Path, artifact_names: tuple[str, ...]) -> Hit | None:
    """The recorded build of `key` if nothing it depended on has changed, else None."""
    try:
        data = json.loads(_record_path(key, root).read_text())
    except (OSError, ValueError):
        return None
    if data.get("format") != FORMAT:
        return None
    record = SourceRecord(data["files"], data["listings"])
    build_key = data["build_key"]
    entry = root / build_key[:2] / build_key
    if not (entry / ".ready").is_file() or not all((entry / n).is_file()
                                                    for n in artifact_names):
        return None
    if not record.unchanged():
        return None
    return Hit(data["name"], build_key, entry, data.get("warnings", []))


def store(key: str, root: Path, record: SourceRecord, *, build_key: str, name: str,
          warnings: list[dict]) -> None:
    """Write the record of a successful build (atomically; the last build wins)."""
    path = _record_path(key, root)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}")
    tmp.write_text(json.dumps({"format": FORMAT, "build_key": build_key, "name": name,
                               "files": record.files, "listings": record.listings,
                               "warnings": warnings}, sort_keys=True))
    os.replace(tmp, path)


# ---- warnings --------------------------------------------------------------------------------

def dump_diagnostic(d: Any) -> dict:
    s = d.span
    return {"code": d.code, "message": d.message, "notes": list(d.notes), "help": d.help,
            "severity": d.severity,
            "span": None if s is None else [s.file, s.line, s.col, s.end_line, s.end_col]}


def load_diagnostic(row: dict) -> Any:
    from hlc.diagnostics import SOURCES, Diagnostic, Span
    span = None
    if row["span"] is not None:
        span = Span(*row["span"])
        if not span.is_generated and span.file not in SOURCES.texts:
            try:  # so the warning quotes its source line, as after a real front end
                SOURCES.add(span.file, Path(span.file).read_bytes().decode("utf-8", "replace"))
            except OSError:
                pass
    return Diagnostic(row["code"], row["message"], span, tuple(row["notes"]), row["help"],
                      row["severity"])
