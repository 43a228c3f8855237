"""A recording cut at any byte, or left by a killed writer, reads back every complete block."""

from __future__ import annotations

import io
import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Chunk
from mcap.reader import make_reader
from mcap.stream_reader import breakup_chunk
from mcap.records import Message

from logs.errors import RecordingError, TruncatedRecordingWarning
from logs.run import RunWriter, read_run

BLOCK = 50


def chunk_spans(path: Path) -> list[tuple[int, int, int]]:
    """(start, end, /steps rows) of every chunk record, by walking the top-level records."""
    data = path.read_bytes()
    with open(path, "rb") as f:
        summary = make_reader(f).get_summary()
    steps_id = next(c.id for c in summary.channels.values() if c.topic == "/steps")
    spans, i = [], 8
    while i + 9 <= len(data):
        opcode, length = data[i], int.from_bytes(data[i + 1 : i + 9], "little")
        if opcode == Opcode.FOOTER:
            break
        if opcode == Opcode.CHUNK:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(data[i + 9 : i + 9 + length])))
            rows = sum(
                len(r.data) // 40 for r in breakup_chunk(chunk) if isinstance(r, Message) and r.channel_id == steps_id
            )
            spans.append((i, i + 9 + length, rows))
        i += 9 + length
    return spans


@pytest.fixture
def recording(tmp_path, steps_factory, trial_factory, network):
    rows, states = steps_factory(n_trials=3, n_steps=400, n_nodes=20, seed=1)
    rng = np.random.default_rng(0)
    path = tmp_path / "full.mcap"
    with RunWriter(path, meta={"seed": 7}, network=network, block_size=BLOCK, chunk_size=6000) as w:
        for t in range(3):
            w.write_steps(rows[rows["trial"] == t])
            w.write_trial(trial_factory(t, rng, 20))
    return path, rows, states


def test_cut_at_many_offsets(tmp_path, recording):
    path, rows, states = recording
    data = path.read_bytes()
    spans = chunk_spans(path)
    assert len(spans) > 10 and sum(r for *_, r in spans) == len(rows)
    # cuts: inside, just after and just before the end of several chunks, plus arbitrary bytes
    rng = np.random.default_rng(11)
    cuts = {spans[0][0] + 30, spans[0][1], spans[1][1] - 1, spans[3][1], spans[3][1] + 1, spans[-1][1] - 5, spans[-1][1]}
    cuts |= {(a + b) // 2 for a, b, _ in spans[::4]}
    cuts |= set(rng.integers(0, len(data) - 1, 6).tolist()) - set(range(spans[0][0]))
    cuts.add(len(data) - 3)  # inside the closing magic: every block is there
    cut_path = tmp_path / "cut.mcap"
    for cut in sorted(cuts):
        cut_path.write_bytes(data[:cut])
        expected = sum(r for _, end, r in spans if end <= cut)
        with pytest.warns(TruncatedRecordingWarning, match=r"The recording '.*cut\.mcap' is incomplete: .*complete chunks"):
            run = read_run(cut_path)
        assert not run.complete
        assert len(run.table) == expected, cut
        assert expected % BLOCK == 0  # only whole blocks
        np.testing.assert_array_equal(run.table, rows[:expected])
        np.testing.assert_array_equal(run.states(), states[:expected])
        if cut >= spans[0][1]:  # meta and network are in the first chunk, flushed at once
            assert run.meta == {"seed": 7} and run.network["n"] == 20
        else:
            assert run.meta == {} and run.network == {}
        assert list(run.steps.columns)[-1] == "x20"


def test_cut_before_first_chunk(tmp_path, recording):
    path, _, _ = recording
    first_chunk = chunk_spans(path)[0]
    cut = tmp_path / "early.mcap"
    cut.write_bytes(path.read_bytes()[: first_chunk[0] + 20])
    with pytest.warns(TruncatedRecordingWarning, match="ends inside a record"):
        run = read_run(cut)
    assert run.meta == {} and len(run.table) == 0 and run.n_nodes == 20


def test_cut_inside_header_is_an_error(tmp_path, recording):
    path, _, _ = recording
    cut = tmp_path / "tiny.mcap"
    cut.write_bytes(path.read_bytes()[:12])
    with pytest.raises(RecordingError, match=r"The file '.*tiny\.mcap' is not a readable MCAP file"):
        read_run(cut)


def test_damaged_chunk_stops_reading_there(tmp_path, recording):
    path, rows, _ = recording
    spans = chunk_spans(path)
    data = bytearray(path.read_bytes())
    start, end, _ = spans[5]
    data[(start + end) // 2] ^= 0xFF  # flip bits inside chunk 5's compressed data
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(bytes(data))
    with pytest.warns(TruncatedRecordingWarning, match="damaged"):
        run = read_run(bad)
    expected = sum(r for *_, r in spans[:5])
    np.testing.assert_array_equal(run.table, rows[:expected])


KILLED_WRITER = textwrap.dedent(
    """
    import os, signal, sys
    import numpy as np
    sys.path.insert(0, sys.argv[2])
    from conftest import make_steps
    from logs.run import RunWriter
    rows, _ = make_steps(n_trials=2, n_steps=500, n_nodes=20, seed=3)
    w = RunWriter(sys.argv[1], meta={"seed": 3}, network={"n": 20}, block_size=100, chunk_size=30000, overwrite=True, playback=False)
    w.write_steps(rows)
    print(w.partial_path, flush=True)
    os.kill(os.getpid(), signal.SIGKILL)
    """
)


@pytest.mark.skipif(not hasattr(signal, "SIGKILL"), reason="needs SIGKILL")
def test_killed_writer_leaves_a_readable_partial_file(tmp_path, steps_factory):
    out = tmp_path / "run.mcap"
    out.write_bytes(b"an older recording")
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-c", KILLED_WRITER, str(out), str(Path(__file__).parent)],
        capture_output=True, text=True, env=env, timeout=60,
    )  # fmt: skip
    assert proc.returncode == -signal.SIGKILL, proc.stderr
    partial = Path(proc.stdout.strip())
    assert partial.parent == tmp_path and partial.name.startswith(".run.mcap.partial-")
    assert out.read_bytes() == b"an older recording"  # the existing file is untouched
    rows, _ = steps_factory(n_trials=2, n_steps=500, n_nodes=20, seed=3)
    with pytest.warns(TruncatedRecordingWarning, match="incomplete"):
        run = read_run(partial)
    n = len(run.table)
    assert 0 < n < len(rows) and n % 100 == 0  # the chunk in progress is lost, whole blocks remain
    np.testing.assert_array_equal(run.table, rows[:n])
    assert run.meta == {"seed": 3}
