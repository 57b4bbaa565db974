"""Loop rerolling: runs of statements that repeat with shifted array indices -> C `for` loops.

An array of components (`Segment seg[1000]`), or the same equipment instanced many times,
flattens into the same few statements over and over, each time with other indices::

    v[7] = x[2] - x[0];       v[20] = x[4] - x[2];       v[33] = x[6] - x[4];  ...

Unrolled, a 1,000-segment chain's right-hand side is 0.6 MB of machine code, more than a
core's L2 cache: it runs at the speed of instruction fetch from L3.  Here a run of at least 4
repetitions (and 16 statements) of a unit of k statements whose indices differ by the same
strides from one repetition to the next becomes one loop over the first unit::

    for (int32_t hlc_i = 0; hlc_i < 1000; hlc_i++) {
      v[7 + 13*hlc_i] = x[2 + 2*hlc_i] - x[0 + 2*hlc_i];
      ...
    }

The loop runs the same operations in the same order as the unrolled statements, so results
are bit-identical.  A unit's common-subexpression temporaries (``const hlc_real q12 = ...``)
become locals of the loop body; a unit qualifies only if its temporaries are read inside it
alone, and it reads none from before it.

Works on printed C statements (`Line`): the shape of a statement is its text with the array
indices and temporary numbers taken out.  `reroll` is linear in practice: each statement is
compared only with later statements of its own shape at most `MAX_BODY` statements ahead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hlc.codegen.cprinter import NUMBERED

MIN_REPEATS = 4  # fewer repetitions stay unrolled,
MIN_STATEMENTS = 16  # and so do runs of fewer statements (a loop's own cost is not worth it)
MAX_BODY = 64  # statements in one repetition at most
LOOP_INDEX = "hlc_i"  # no generated local has this name


@dataclass(slots=True)
class Line:
    """One printed C statement (no comment), taken apart for rerolling: its shape (the text
    without array indices and temporary numbers: statements of equal shape differ only in
    those numbers), its array indices and its temporaries."""

    text: str
    comment: str | None = None  # readable name of the target (already comment-safe)
    defines: int | None = None  # the temporary it declares, if any
    shape: str = ""
    pieces: list[str] = field(default_factory=list)  # text, number, text, ..., text
    indices: tuple[int, ...] = ()
    temps: tuple[int, ...] = ()  # temporaries in the text, in order (the defined one too)

    def __post_init__(self) -> None:
        pieces = self.pieces = NUMBERED.split(self.text)
        if len(pieces) == 1:
            self.shape = self.text
            return
        self.shape = "\0".join(pieces[0::2])
        indices: list[int] = []
        temps: list[int] = []
        for j in range(1, len(pieces), 2):
            (indices if pieces[j - 1][-1] == "[" else temps).append(int(pieces[j]))
        self.indices, self.temps = tuple(indices), tuple(temps)


@dataclass(slots=True)
class Loop:
    """A rerolled run: `count` repetitions of `n_stmts` statements, as C `lines`."""

    lines: list[str]
    n_stmts: int
    count: int


class _Block:
    """The statements being rerolled, indexed for `_run`.

    A statement's key is its shape plus, for each temporary it reads, how many statements
    back that one was defined: units of equal keys use their temporaries alike.  `reach`:
    the first statement a statement reads from; `escape`: the last one that reads the
    temporary it defines (itself if none)."""

    def __init__(self, lines: list[Line]):
        self.lines = lines
        defined: dict[int, int] = {}
        keys: dict[str, int] = {}
        self.ids: list[int] = []
        self.reach: list[int] = []
        self.escape = list(range(len(lines)))
        self.offsets = [0]  # of each statement's indices in `flat`
        flat: list[int] = []
        for pos, line in enumerate(lines):
            reads = [t for t in line.temps if t != line.defines]
            if reads:
                back = [pos - defined[t] for t in reads if t in defined]
                external = len(back) < len(reads)
                key = line.shape + "\1" + ",".join(map(str, back)) + ("\2" if external else "")
                self.reach.append(-1 if external else pos - max(back, default=0))
                for d in back:
                    self.escape[pos - d] = pos
            else:
                key = line.shape
                self.reach.append(pos)
            self.ids.append(keys.setdefault(key, len(keys)))
            if line.defines is not None:
                defined[line.defines] = pos
            flat += line.indices
            self.offsets.append(len(flat))
        self.flat = flat

    def run(self, i: int, k: int) -> tuple[int, list[int]] | None:
        """The longest valid run of units of k statements from i: (repetitions, strides)."""
        ids, n, off, flat = self.ids, len(self.lines), self.offsets, self.flat
        unit = ids[i:i + k]
        reps = 1
        while i + (reps + 1) * k <= n and ids[i + reps * k:i + (reps + 1) * k] == unit:
            reps += 1
        if reps < MIN_REPEATS or reps * k < MIN_STATEMENTS or min(self.reach[i:i + k]) < i:
            return None  # (equal keys: every unit reads before itself if the first does)
        prev = flat[off[i + k]:off[i + 2 * k]]
        strides = [b - a for a, b in zip(flat[off[i]:off[i + k]], prev)]
        for u in range(2, reps):
            cur = flat[off[i + u * k]:off[i + (u + 1) * k]]
            if any(b - a != s for a, b, s in zip(prev, cur, strides)):
                reps = u  # units 0..u-1 share the strides
                break
            prev = cur
        # no temporary of the run may be read after it: the most units whose readers all
        # come before their end
        valid, top = 0, -1
        for u in range(reps):
            top = max(top, max(self.escape[i + u * k:i + (u + 1) * k]))
            if top < i + (u + 1) * k:
                valid = u + 1
        reps = valid
        if reps < MIN_REPEATS or reps * k < MIN_STATEMENTS:
            return None
        return reps, strides


def _index_text(base: int, stride: int) -> str:
    if stride == 0:
        return str(base)
    if stride == 1:
        return f"{base} + {LOOP_INDEX}"
    if stride > 0:
        return f"{base} + {stride}*{LOOP_INDEX}"
    return f"{base} - {-stride}*{LOOP_INDEX}"


def _loop(lines: list[Line], i: int, k: int, reps: int, strides: list[int]) -> Loop:
    body: list[str] = []
    s = 0
    for line in lines[i:i + k]:
        pieces = list(line.pieces)
        for j in range(1, len(pieces), 2):
            if pieces[j - 1][-1] == "[":
                pieces[j] = _index_text(int(pieces[j]), strides[s])
                s += 1
        body.append("  " + "".join(pieces))
    names = [line.comment for line in lines[i:i + k] if line.comment]
    note = f" /* {names[0]}{', ...' if len(names) > 1 else ''} ({reps} times) */" if names else ""
    head = f"for (int32_t {LOOP_INDEX} = 0; {LOOP_INDEX} < {reps}; {LOOP_INDEX}++) {{{note}"
    return Loop([head, *body, "}"], k, reps)


def reroll(lines: list[Line]) -> list[Line | Loop]:
    """`lines` with every run of at least `MIN_REPEATS` index-shifted repetitions as a `Loop`
    (the longest run from each position; greedy from the start)."""
    block = _Block(lines)
    ids = block.ids
    following: list[int] = [-1] * len(lines)  # next position of the same key
    seen: dict[int, int] = {}
    for pos in range(len(lines) - 1, -1, -1):
        following[pos] = seen.get(ids[pos], -1)
        seen[ids[pos]] = pos
    out: list[Line | Loop] = []
    i, n = 0, len(lines)
    while i < n:
        best: tuple[int, int, list[int]] | None = None
        first, j = ids[i], following[i]
        while j != -1 and j - i <= MAX_BODY:
            k = j - i
            j = following[j]
            last = i + (MIN_REPEATS - 1) * k  # (MIN_REPEATS >= 3)
            if last >= n or ids[last] != first or ids[i + 2 * k] != first:
                continue  # most candidates: a first statement of the later units differs
            run = block.run(i, k)
            if run is not None and (best is None or run[0] * k > best[0] * best[1]):
                best = (k, run[0], run[1])
        if best is None:
            out.append(lines[i])
            i += 1
            continue
        k, reps, strides = best
        out.append(_loop(lines, i, k, reps, strides))
        i += k * reps
    return out
