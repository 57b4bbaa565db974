"""Command-line options and parameter files: malformed input gives a clear error and exit 2,
never a crash (run under AddressSanitizer + UBSan where the compiler supports it)."""

from __future__ import annotations

import json
import random
import re

import pytest

from hlcrt_build import run_exe

pytestmark = pytest.mark.sundials

SANITIZER_MARKS = ("AddressSanitizer", "runtime error:", "LeakSanitizer", "Segmentation", "core dumped")


@pytest.fixture(scope="module")
def exe(builder, asan_ok):
    return builder.model_exe("oscillator", sanitize=asan_ok)


def assert_clean(proc):
    assert proc.returncode >= 0, f"killed by signal {-proc.returncode}"
    for mark in SANITIZER_MARKS:
        assert mark not in proc.stderr, proc.stderr


BAD_OPTIONS = [
    (["--stop-time"], "--stop-time expects a number"),
    (["--stop-time", "abc"], "--stop-time expects a number, got 'abc'"),
    (["--stop-time=1x"], "got '1x'"),
    (["--stop-time", "-1"], "stop time -1 must be greater than start time 0"),
    (["--interval", "0"], "--interval expects a positive number"),
    (["--interval", "-0.1"], "--interval expects a positive number"),
    (["--tolerance", "2"], "--tolerance expects a number in (0, 1)"),
    (["--tolerance", "nan"], "--tolerance expects a number"),
    (["--max-steps", "1.5"], "--max-steps expects a positive integer"),
    (["--linear-solver", "lu"], "--linear-solver expects auto, dense, klu or band"),
    (["-o"], "option -o needs a file name"),
    (["-p"], "option -p needs NAME=VALUE"),
    (["-p", "omega"], "-p expects NAME=VALUE, got 'omega'"),
    (["-p", "=3"], "missing parameter name"),
    (["-p", "omega="], "is not a finite decimal number"),
    (["-p", "omega=abc"], "'abc' is not a finite decimal number"),
    (["-p", "omega=inf"], "not a finite decimal number"),
    (["-p", "omega=nan"], "not a finite decimal number"),
    (["-p", "omega=0x10"], "not a finite decimal number"),
    (["-p", "omega=1e999"], "not a finite decimal number"),
    (["-p", "omgea=1"], "no parameter 'omgea' (did you mean 'omega'?)"),
    (["-p", "nosuchthing=1"], "has no parameter 'nosuchthing'"),
    (["-p", "seg[1].mass.s=1"], "'seg[1].mass.s' is a state of model Tests.Oscillator, not a parameter"),
    (["-p", "nHarm=1.5"], "is an Integer"),
    (["-p", "useDamping=2"], "is a Boolean"),
    (["--params"], "option --params needs a JSON file"),
    (["--params", "missing.json"], "cannot read parameter file 'missing.json'"),
    (["--frobnicate"], "unknown option '--frobnicate'"),
    (["stray"], "unexpected argument 'stray'"),
]


@pytest.mark.parametrize("args,message", BAD_OPTIONS, ids=[" ".join(a) for a, _ in BAD_OPTIONS])
def test_malformed_options_exit_2(exe, tmp_path, args, message):
    proc = run_exe(exe, *args, cwd=tmp_path)
    assert_clean(proc)
    assert proc.returncode == 2, proc.stderr
    assert "error:" in proc.stderr and message in proc.stderr, proc.stderr
    assert not list(tmp_path.glob("*_res.csv"))  # nothing simulated


def test_help_and_good_options(exe, tmp_path):
    proc = run_exe(exe, "--help", cwd=tmp_path)
    assert proc.returncode == 0
    for opt in ["-o FILE", "--stop-time", "--interval", "--tolerance", "-p NAME=VALUE", "--params"]:
        assert opt in proc.stdout
    proc = run_exe(exe, "--stop-time=0.5", "--interval=0.1", "--tolerance=1e-6", "-pomega=3",
                   "-p", " zeta = 0.2 ", "-p", "useDamping=true", "-o", "r.csv", cwd=tmp_path)
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 7


BAD_JSON = [
    ("", "1:1", "expected '{'"),
    ("[]", "1:1", "expected '{' (a JSON object of parameter values), found '['"),
    ('"omega"', "1:1", "expected '{'"),
    ("\x00", "1:1", "found byte 0x00"),
    ("{", "1:2", "expected a parameter name in double quotes, found end of input"),
    ('{"omega": }', "1:11", "expected a value for \"omega\", found '}'"),
    ('{"omega": 1,}', "1:13", "expected a parameter name in double quotes, found '}'"),
    ('{"omega" 1}', "1:10", "expected ':' after \"omega\""),
    ('{"omega": 1 "zeta": 2}', "1:13", "expected ',' or '}' after the value of \"omega\""),
    ('{"omega": 1', "1:12", "found end of input"),
    ('{"omega": "2"}', "1:11", "must be a number, true or false, not a string"),
    ('{"omega": [1]}', "1:11", "not an array"),
    ('{"omega": {"a": 1}}', "1:11", "not an object"),
    ('{"omega": null}', "1:11", "not null"),
    ('{"omega": NaN}', "1:11", "expected a value"),
    ('{"omega": Infinity}', "1:11", "expected a value"),
    ('{"omega": -Infinity}', "1:12", "invalid number"),
    ('{"omega": 01}', "1:12", "expected ',' or '}'"),
    ('{"omega": 1.}', "1:13", "digits expected after '.'"),
    ('{"omega": .5}', "1:11", "expected a value"),
    ('{"omega": 1e}', "1:13", "digits expected in the exponent"),
    ('{"omega": -}', "1:12", "invalid number"),
    ('{"omega": +1}', "1:11", "expected a value"),
    ('{"omega": 1e999}', "1:11", "number out of range"),
    ('{"omega": 1} x', "1:14", "unexpected 'x' after the closing '}'"),
    ('{"omega": 1}{}', "1:13", "after the closing '}'"),
    ('{"omgea": 1}', "1:2", "no parameter 'omgea' (did you mean 'omega'?)"),
    ('{"omega": 1, "omega": 2}', "1:14", "duplicate parameter \"omega\""),
    ('{"nHarm": 1.5}', "1:11", "is an Integer"),
    ('{"useDamping": 2}', "1:16", "is a Boolean"),
    ('{"omega_d": 1}', "1:13", "computed from other parameters"),
    ('{"energy": 1}', "1:2", "is a computed variable"),
    ('{"omega\n": 1}', "1:8", "control character (byte 0x0a) in a string"),
    ('{"a\\x": 1}', "1:4", "invalid escape '\\x'"),
    ('{"\\u12": 1}', "1:3", "invalid \\u escape"),
    ('{"\\ud800": 1}', "1:3", "unpaired UTF-16 surrogate"),
    ('{"\\udc00\\u0041": 1}', "1:3", "unpaired UTF-16 surrogate"),
    ('{"om', "1:2", "unterminated string"),
    ('{"\\u00e9": 1}', "1:2", "printable ASCII"),
    ('{\n  "omega": 1,\n  "zeta": x\n}', "3:11", "expected a value for \"zeta\", found 'x'"),
    ('{"' + "a" * 10000 + '": 1}', "1:2", "string too long"),
    ('{"omega": ' + "1" * 200 + "}", "1:11", "number too long"),
    ("{" + "[" * 100000, "1:2", "expected a parameter name"),
    ('{"omega": ' + "[" * 100000, "1:11", "not an array"),
]


@pytest.mark.parametrize("text,pos,message", BAD_JSON,
                         ids=[f"{i}:{t[:20]!r}" for i, (t, _, _) in enumerate(BAD_JSON)])
def test_malformed_json_parameter_files(exe, tmp_path, text, pos, message):
    (tmp_path / "p.json").write_bytes(text.encode("utf-8"))
    proc = run_exe(exe, "--params", "p.json", "--dry-run", cwd=tmp_path)
    assert_clean(proc)
    assert proc.returncode == 2, proc.stderr
    assert f"p.json:{pos}: " in proc.stderr, proc.stderr
    assert message in proc.stderr, proc.stderr


GOOD_JSON = [
    "{}",
    " \n\t{ } \n",
    '\ufeff{"omega": 3}',
    '{"omega": 3, "zeta": 0, "s0": -1.5e-3, "v0": 2E+2, "useDamping": false, "nHarm": -2}',
    '{"om\\u0065ga": 3}',
    '{"useDamping": true}',
]


@pytest.mark.parametrize("text", GOOD_JSON)
def test_good_json_parameter_files(exe, tmp_path, text):
    (tmp_path / "p.json").write_bytes(text.encode("utf-8"))
    proc = run_exe(exe, "--params", "p.json", "--dry-run", cwd=tmp_path)
    assert_clean(proc)
    assert proc.returncode == 0, proc.stderr
    assert "options and parameters ok" in proc.stdout


def test_json_values_reach_the_model(exe, tmp_path):
    (tmp_path / "p.json").write_text(json.dumps({"omega": 4.5, "nHarm": 7, "useDamping": False}))
    proc = run_exe(exe, "--params", "p.json", "--list", cwd=tmp_path)
    assert proc.returncode == 0
    assert re.search(r"omega = 4\.5\b", proc.stdout)
    assert re.search(r"nHarm = 7\b", proc.stdout)
    assert re.search(r"useDamping = 0\b", proc.stdout)


def mutate(rng: random.Random, data: bytes) -> bytes:
    b = bytearray(data)
    for _ in range(rng.randint(1, 4)):
        op = rng.random()
        i = rng.randrange(len(b) + 1)
        if op < 0.3 and b:
            b[min(i, len(b) - 1)] = rng.randrange(256)
        elif op < 0.55:
            b[i:i] = bytes([rng.choice(b'{}[]":,.-+eE0123456789 \\\n\tu"ntfal')])
        elif op < 0.75 and b:
            del b[min(i, len(b) - 1)]
        elif op < 0.9:
            b = b[:i]
        else:
            b[i:i] = b[rng.randrange(len(b) + 1):][:rng.randint(1, 20)]
    return bytes(b)


def test_fuzz_json_parameter_files(exe, tmp_path):
    rng = random.Random(20261214)
    seeds = [s.encode() for s in GOOD_JSON[3:]] + [
        b'{"omega": 2.5, "zeta": 0.3}', b'{"s0": 1, "v0": -1, "nHarm": 3}']
    outcomes = {}
    for i in range(300):
        if i % 10 == 9:
            data = bytes(rng.randrange(256) for _ in range(rng.randint(0, 64)))
        else:
            data = mutate(rng, rng.choice(seeds))
        (tmp_path / "f.json").write_bytes(data)
        proc = run_exe(exe, "--params", "f.json", "--dry-run", cwd=tmp_path, timeout=60)
        assert_clean(proc)
        # 0: valid; 2: rejected with a positioned message; 3: valid JSON, values refused by the model
        assert proc.returncode in (0, 2, 3), (data, proc.stderr)
        if proc.returncode == 2:
            assert re.search(r"f\.json:\d+:\d+: ", proc.stderr), (data, proc.stderr)
        outcomes[proc.returncode] = outcomes.get(proc.returncode, 0) + 1
    assert outcomes.get(2, 0) > 100 and outcomes.get(0, 0) > 5, outcomes
