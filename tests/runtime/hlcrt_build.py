"""Build helpers and result readers for the C runtime tests (used by conftest.py and the tests).

How a model executable is put together (the lead will move this logic to hlc/codegen/build.py;
runtime/README.md describes the same recipe):

1. ``.venv/sundials.json`` (written by scripts/sundials.sh) says where SUNDIALS is: include dirs,
   ``defines`` (HLC_HAVE_KLU=1, HLC_USE_CVODES=1), and the static libraries in link order.
2. The runtime sources ``runtime/src/*.c`` are compiled once per flag set into ``libhlcrt.a``.
3. The model's C file is compiled with ``-I runtime/include`` only (it never sees SUNDIALS).
4. Link: model object, ``libhlcrt.a``, then ``static_libs`` and ``system_libs`` from the JSON.

Everything is compiled with -Wall -Wextra -Werror: the runtime must stay warning-free.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import struct
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
RUNTIME = REPO / "runtime"
MODELS = Path(__file__).resolve().parent / "models"
CC = os.environ.get("CC", "gcc")
WARN = ["-Wall", "-Wextra", "-Werror"]
SANITIZE = ["-fsanitize=address,undefined", "-fno-omit-frame-pointer", "-fno-sanitize-recover=all"]


def sundials_info() -> dict | None:
    """The SUNDIALS record written by the bootstrap, or None."""
    path = Path(os.environ.get("HLC_SUNDIALS_JSON", REPO / ".venv" / "sundials.json"))
    if not path.is_file():
        return None
    info = json.loads(path.read_text())
    if not all(Path(p).exists() for p in info["include_dirs"] + info["static_libs"]):
        return None
    return info


def compile_flags(info: dict, *, opt: str = "-O1", sanitize: bool = False,
                  pic: bool = False) -> list[str]:
    """Flags for compiling the runtime (which includes SUNDIALS headers)."""
    flags = ["-std=c11", opt, *WARN, f"-I{RUNTIME / 'include'}"]
    flags += [f"-I{d}" for d in info["include_dirs"]]
    flags += [f"-D{d}" for d in info["defines"]]
    if sanitize:
        flags += SANITIZE
    if pic:
        flags.append("-fPIC")
    return flags


def link_libs(info: dict) -> list[str]:
    """SUNDIALS + KLU static libraries and system libraries, in link order."""
    return list(info["static_libs"]) + list(info["system_libs"])


def _run(cmd: list[str], cwd: Path | None = None) -> None:
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"command failed ({proc.returncode}): {' '.join(cmd)}\n"
                           f"{proc.stdout}\n{proc.stderr}")
    if proc.stderr.strip():  # -Werror makes warnings fatal; anything else is worth seeing
        raise RuntimeError(f"compiler printed messages: {' '.join(cmd)}\n{proc.stderr}")


@dataclass
class Builder:
    info: dict
    root: Path

    def runtime_lib(self, *, sanitize: bool = False, pic: bool = False) -> Path:
        """libhlcrt.a for one flag set (built once per session)."""
        key = ("asan" if sanitize else "plain") + ("-pic" if pic else "")
        out = self.root / f"rt-{key}"
        lib = out / "libhlcrt.a"
        if lib.exists():
            return lib
        out.mkdir(parents=True, exist_ok=True)
        objs = []
        for src in sorted((RUNTIME / "src").glob("*.c")):
            if pic and src.name == "main_exe.c":
                continue  # a shared library has no main
            obj = out / (src.stem + ".o")
            _run([CC, *compile_flags(self.info, sanitize=sanitize, pic=pic), "-c", str(src),
                  "-o", str(obj)])
            objs.append(str(obj))
        _run(["ar", "rcs", str(lib), *objs])
        return lib

    def model_exe(self, model: str, *defines: str, sanitize: bool = False,
                  internal: bool = False) -> Path:
        """Compile tests/runtime/models/<model>.c and link it into an executable.

        ``internal``: a check of the runtime's own parts, compiled like the runtime (it sees
        the SUNDIALS headers), not like a model."""
        src = MODELS / f"{model}.c"
        key = hashlib.sha256((src.read_text() + repr(defines) + repr(sanitize)
                              + repr(internal)).encode()).hexdigest()[:12]
        exe = self.root / f"{model}-{key}"
        if exe.exists():
            return exe
        lib = self.runtime_lib(sanitize=sanitize)
        obj = exe.with_suffix(".o")
        mflags = (compile_flags(self.info) if internal
                  else ["-std=c11", "-O1", *WARN, f"-I{RUNTIME / 'include'}"])
        mflags += [f"-D{d}" for d in defines]
        if sanitize:
            mflags += SANITIZE
        _run([CC, *mflags, "-c", str(src), "-o", str(obj)])
        _run([CC, *(SANITIZE if sanitize else []), str(obj), str(lib), *link_libs(self.info),
              "-o", str(exe)])
        return exe

    def model_shared(self, model: str, *defines: str) -> Path:
        """The model + runtime (without main) as a shared library, SUNDIALS linked statically."""
        src = MODELS / f"{model}.c"
        so = self.root / f"lib{model}.so"
        if so.exists():
            return so
        lib = self.runtime_lib(pic=True)
        mflags = ["-std=c11", "-O1", "-fPIC", *WARN, f"-I{RUNTIME / 'include'}"]
        mflags += [f"-D{d}" for d in defines]
        _run([CC, *mflags, "-shared", str(src), "-Wl,--whole-archive", str(lib),
              "-Wl,--no-whole-archive", *self.info.get("shared_ldflags", []),
              *link_libs(self.info), "-Wl,--no-undefined",
              "-o", str(so)])
        return so


def sanitizer_works(root: Path) -> bool:
    src = root / "asan_probe.c"
    src.write_text("int main(void) { return 0; }\n")
    exe = root / "asan_probe"
    proc = subprocess.run([CC, *SANITIZE, str(src), "-o", str(exe)], capture_output=True)
    if proc.returncode != 0:
        return False
    return subprocess.run([str(exe)], capture_output=True).returncode == 0


def run_exe(exe: Path, *args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    env = dict(os.environ)
    env.setdefault("ASAN_OPTIONS", "detect_leaks=1:abort_on_error=0")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
    return subprocess.run([str(exe), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, env=env)


# --------------------------------------------------------------------------------------------
# result readers (numpy only)
# --------------------------------------------------------------------------------------------

def read_csv(path: Path) -> tuple[list[str], np.ndarray]:
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    data = np.array([[float(v) for v in ln.split(",")] for ln in lines[1:]], dtype=float)
    return header, data.reshape(len(lines) - 1, len(header))


_MAT_DTYPES = {0: "<f8", 1: "<f4", 2: "<i4", 3: "<i2", 4: "<u2", 5: "<u1"}


def read_mat4(path: Path) -> dict[str, tuple[int, np.ndarray]]:
    """All matrices of a little-endian MAT v4 file: name -> (type code, 2-D array)."""
    raw = path.read_bytes()
    pos, out = 0, {}
    while pos < len(raw):
        mopt, mrows, ncols, imagf, namlen = struct.unpack_from("<5i", raw, pos)
        pos += 20
        m, o, p, t = mopt // 1000, (mopt // 100) % 10, (mopt // 10) % 10, mopt % 10
        assert (m, o, imagf) == (0, 0, 0), f"unexpected MAT v4 header {mopt} {imagf}"
        name = raw[pos:pos + namlen].rstrip(b"\0").decode()
        pos += namlen
        dt = np.dtype(_MAT_DTYPES[p])
        n = mrows * ncols
        data = np.frombuffer(raw, dtype=dt, count=n, offset=pos)
        pos += n * dt.itemsize
        out[name] = (mopt, data.reshape(ncols, mrows).T)  # column-major
    return out


def read_dymola_mat(path: Path) -> tuple[list[str], dict[str, np.ndarray], dict[str, str], dict]:
    """Decode the Dymola/OpenModelica trajectory layout: (names, name -> values over time,
    name -> description, raw matrices)."""
    mats = read_mat4(path)

    def strings(mat: np.ndarray) -> list[str]:  # one string per column (binTrans)
        return [bytes(mat[:, j].astype(np.uint8)).rstrip(b"\0").decode()
                for j in range(mat.shape[1])]

    names = strings(mats["name"][1])
    descs = strings(mats["description"][1])
    info = mats["dataInfo"][1]
    d1, d2 = mats["data_1"][1], mats["data_2"][1]
    values = {}
    for j, name in enumerate(names):
        mat, idx = int(info[0, j]), int(info[1, j])
        if mat == 0:
            values[name] = d2[0, :]
        elif mat == 1:
            row = d1[abs(idx) - 1, :]
            values[name] = np.sign(idx) * np.full(d2.shape[1], row[0])
        else:
            values[name] = np.sign(idx) * d2[abs(idx) - 1, :]
    return names, values, dict(zip(names, descs)), mats
