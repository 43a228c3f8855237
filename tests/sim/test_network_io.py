"""sim.network_io: exact JSON and .bnet round trips, hand-written .bnet files, plain-parser readability, bad files."""

import json
import re
from itertools import product

import numpy as np
import pytest

from logs.errors import BNRoboticsError, NetworkFormatError
from sim.network import BooleanNetwork, random_network
from sim.network_io import from_bnet, from_json, load_network, network_from_dict, network_to_dict, save_network, to_bnet, to_json

FIG1_BNET = "targets, factors\nx1, x2 & x3\nx2, x1 | x3\nx3, x1 | x2\n"
AND, OR = [0, 0, 0, 1], [0, 1, 1, 1]


def fig1():
    return BooleanNetwork([(1, 2), (0, 2), (0, 1)], [AND, OR, OR])


def mixed_network(seed, n=None):
    """A network with every in-degree 0..4, constant tables, fictitious regulators, self-loops, roles, names."""
    g = np.random.default_rng(seed)
    n = n or int(g.integers(5, 14))
    regs, tabs = [], []
    for i in range(n):
        k = int(g.integers(0, 5))
        r = tuple(int(j) for j in g.choice(n, size=min(k, n), replace=False))
        kind = g.integers(0, 4)
        if kind == 0:  # constant table over its regulators (all regulators fictitious)
            t = np.full(1 << len(r), int(g.integers(0, 2)))
        elif kind == 1 and len(r) >= 2:  # depends on the first regulator only
            t = np.array([(row >> (len(r) - 1)) & 1 for row in range(1 << len(r))])
        else:
            t = g.integers(0, 2, 1 << len(r))
        regs.append(r)
        tabs.append(t)
    names = [f"{['x', 'node_', 'Gene.', 'a'][i % 4]}{i}" for i in range(n)]
    roles = g.permutation(n)
    return BooleanNetwork(
        regs,
        tabs,
        names=names,
        inputs=[int(v) for v in roles[:2]],
        outputs=[int(v) for v in roles[2:4]],
        metadata={"seed": seed, "note": "mixed", "nested": {"a": [1, 2]}},
    )


def same(a, b):
    assert a == b
    assert a.names == b.names and a.inputs == b.inputs and a.outputs == b.outputs
    assert a.regulators == b.regulators
    assert all(np.array_equal(x, y) for x, y in zip(a.tables, b.tables))


# ----------------------------------------------------------------------------- JSON
@pytest.mark.parametrize("seed", range(25))
def test_json_round_trip_mixed(seed):
    net = mixed_network(seed)
    back = from_json(to_json(net))
    same(net, back)
    assert back.metadata == net.metadata
    assert network_from_dict(json.loads(json.dumps(network_to_dict(net)))) == net


@pytest.mark.parametrize("n, k", [(20, 3), (7, 1), (33, 4), (4, 0)])
def test_json_round_trip_random(n, k):
    net = random_network(n, k, rng=n + k, inputs=(0,), outputs=(n - 1,))
    same(net, from_json(to_json(net)))
    same(net, network_from_dict(net.to_dict()))


def test_json_layout():
    d = network_to_dict(fig1())
    assert d == {
        "format": "bnrobotics.network",
        "version": 1,
        "n": 3,
        "names": ["x1", "x2", "x3"],
        "regulators": [[1, 2], [0, 2], [0, 1]],
        "tables": [AND, OR, OR],
        "inputs": [],
        "outputs": [],
        "metadata": {},
    }


# ----------------------------------------------------------------------------- .bnet
@pytest.mark.parametrize("seed", range(40))
def test_bnet_round_trip_mixed(seed):
    net = mixed_network(seed)
    same(net, from_bnet(to_bnet(net)))


@pytest.mark.parametrize("n, k", [(20, 3), (7, 1), (12, 2), (33, 4), (4, 0)])
def test_bnet_round_trip_random(n, k):
    for seed in range(3):
        net = random_network(n, k, rng=seed, inputs=(0, 1), outputs=(2,))
        same(net, from_bnet(to_bnet(net)))


def test_bnet_round_trip_every_function_of_three_variables():
    """All 256 tables over (a, b, c): the minimised DNF must give back the exact table."""
    for code in range(256):
        table = [(code >> r) & 1 for r in range(8)]
        net = BooleanNetwork([(1, 2, 3), (), (), ()], [table, [0], [1], [0]])
        assert from_bnet(to_bnet(net)).tables[0].tolist() == table


def test_bnet_read_of_the_hand_written_figure1():
    net = from_bnet(FIG1_BNET)
    assert net.names == ("x1", "x2", "x3")
    assert net.regulators == ((1, 2), (0, 2), (0, 1))
    assert [t.tolist() for t in net.tables] == [AND, OR, OR]
    assert net.inputs == () and net.outputs == ()
    assert net == fig1()


def test_bnet_regulators_in_order_of_first_appearance():
    text = "targets, factors\nb, c & !a | a & c\na, b\nc, (a | b) & !c\n"
    net = from_bnet(text)
    assert net.names == ("b", "a", "c")  # numbered in the order of their lines
    assert net.regulators == ((2, 1), (0,), (1, 0, 2))
    # b = c & !a | a & c = c, over (c, a): rows 00, 01, 10, 11 -> 0, 0, 1, 1
    assert net.tables[0].tolist() == [0, 0, 1, 1]
    assert net.tables[1].tolist() == [0, 1]
    # c = (a | b) & !c over (a, b, c)
    assert net.tables[2].tolist() == [int((a or b) and not c) for a, b, c in product((0, 1), repeat=3)]


def test_bnet_syntax_variants():
    text = "# a comment\n\nx1, 1\nx2, false\nx3 ,  !(x1 & !x2)  \nx4, TRUE | x3\ntargets, functions\n"
    net = from_bnet(text)
    assert net.regulators == ((), (), (0, 1), (2,))
    assert [t.tolist() for t in net.tables] == [[1], [0], [1, 1, 0, 1], [1, 1]]


def test_bnet_written_for_figure1():
    text = to_bnet(fig1())
    body = [ln for ln in text.splitlines() if not ln.startswith("#")]
    assert body == ["targets, factors", "x1, x2 & x3", "x2, x1 | x3", "x3, x1 | x2"]


def plain_parse(text):
    """An independent, minimal .bnet reader: functions as Python callables of a name->bool dict."""
    funcs = {}
    for line in text.splitlines():
        line = line.strip()
        if not line or line.startswith("#") or line.replace(" ", "").lower() == "targets,factors":
            continue
        target, expr = (p.strip() for p in line.split(",", 1))
        py = re.sub(r"[A-Za-z_][A-Za-z0-9_.]*", lambda m: f"env[{m.group(0)!r}]", expr)
        py = py.replace("&", " and ").replace("|", " or ").replace("!", " not ")
        py = re.sub(r"\b0\b", "False", re.sub(r"\b1\b", "True", py))
        funcs[target] = compile(py.strip(), target, "eval")
    return funcs


def stripped(text):
    return "\n".join(ln for ln in text.splitlines() if not ln.lstrip().startswith("#")) + "\n"


def test_figure1_bnet_is_readable_without_comments():
    text = stripped(to_bnet(fig1()))
    funcs = plain_parse(text)
    assert list(funcs) == ["x1", "x2", "x3"]
    for bits in product((False, True), repeat=3):
        env = dict(zip(("x1", "x2", "x3"), bits))
        want = fig1().step(list(bits))
        assert [bool(eval(funcs[t], {}, {"env": env})) for t in ("x1", "x2", "x3")] == want.tolist()
    assert from_bnet(text) == fig1()


@pytest.mark.parametrize("seed", range(12))
def test_bnet_functions_do_not_depend_on_the_comments(seed):
    """Strip the comment lines: a plain reader computes the same update function on every state."""
    net = mixed_network(seed, n=8)
    text = stripped(to_bnet(net))
    funcs = plain_parse(text)
    ours = from_bnet(text)
    assert list(funcs) == list(net.names) and ours.names == net.names
    for bits in product((False, True), repeat=8):
        env = dict(zip(net.names, bits))
        want = net.step(list(bits))
        assert [bool(eval(funcs[nm], {}, {"env": env})) for nm in net.names] == want.tolist()
        assert ours.step(list(bits)).tolist() == want.tolist()


def test_bnet_without_comments_keeps_only_the_expression_variables():
    net = BooleanNetwork([(1, 2), (0, 2), (0, 1)], [[0, 0, 1, 1], OR, [1, 1, 1, 1]])  # x1 = x2 (x3 fictitious), x3 = 1
    back = from_bnet(stripped(to_bnet(net)))
    assert back.regulators == ((1,), (0, 2), ())
    assert [t.tolist() for t in back.tables] == [[0, 1], OR, [1]]
    assert from_bnet(to_bnet(net)) == net  # with the comments: exact


# ----------------------------------------------------------------------------- files
@pytest.mark.parametrize("suffix", [".json", ".bnet", ".txt"])
def test_save_and_load(tmp_path, suffix):
    net = mixed_network(3)
    path = save_network(net, tmp_path / f"net{suffix}")
    assert path.exists()
    back = load_network(path)
    same(net, back)
    if suffix != ".bnet":
        assert json.loads(path.read_text())["format"] == "bnrobotics.network"


def test_load_sniffs_bnet_text(tmp_path):
    p = tmp_path / "fig1.model"
    p.write_text(FIG1_BNET)
    assert load_network(p) == fig1()


# ----------------------------------------------------------------------------- bad input
@pytest.mark.parametrize(
    "text, pattern",
    [
        ("targets, factors\nx1, x2\nx2 x1\n", r"Line 3: expected 'target, expression'; got 'x2 x1'\."),
        ("x1, x2 &\nx2, x1\n", r"Line 1: unexpected end in expression 'x2 &'\."),
        ("x1, x1\nx2, (x1 | x2\n", r"Line 2: missing '\)' in expression '\(x1 \| x2'\."),
        ("x1, x1 x1\n", r"Line 1: unexpected 'x1' in expression 'x1 x1'\."),
        ("x1, x1 + x1\n", r"Line 1: cannot parse expression 'x1 \+ x1' at '\+ x1'\."),
        ("x1,\n", r"Line 1: empty expression in expression ''\."),
        ("x1, x1\n1x, x1\n", r"Line 2: invalid target name '1x' in '1x, x1'\."),
        ("x1, x1\nx2, x1\nx1, x2\n", r"Line 3: node 'x1' is defined twice\."),
        ("targets, factors\nx1, x2 & y\nx2, x1\n", r"Line 2: expression 'x2 & y' names unknown node 'y'\."),
        ("# only comments\n\n", r"A \.bnet file must define at least one node; found none\."),
        ("# bnrobotics: regulators x1 = x2\nx1, x1\nx2, x1\n", r"Line 2: expression uses \['x1'\] not listed as regulators of 'x1'\."),
        ("# bnrobotics: regulators x1 = zz\nx1, 1\n", r"Regulator comment of 'x1' names unknown node 'zz'\."),
        ("# bnrobotics: inputs = q\nx1, 1\n", r"The 'inputs' comment names unknown node 'q'\."),
    ],
)
def test_bad_bnet(text, pattern):
    with pytest.raises(NetworkFormatError, match=pattern) as info:
        from_bnet(text)
    assert isinstance(info.value, ValueError) and isinstance(info.value, BNRoboticsError)


def test_bad_bnet_file_names_the_file(tmp_path):
    p = tmp_path / "broken.bnet"
    p.write_text("targets, factors\nx1, x2 & y\nx2, x1\n")
    with pytest.raises(NetworkFormatError, match=r"broken\.bnet: Line 2: expression 'x2 & y' names unknown node 'y'"):
        load_network(p)
    with pytest.raises(NetworkFormatError, match=r"Cannot read network file '.*missing\.json'"):
        load_network(tmp_path / "missing.json")
    b = tmp_path / "binary.bnet"
    b.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(NetworkFormatError, match=r"is not text"):
        load_network(b)


def good_dict():
    return network_to_dict(fig1())


@pytest.mark.parametrize(
    "mutate, pattern",
    [
        (lambda d: [1, 2, 3], r"A network JSON must be an object with \"format\": \"bnrobotics\.network\"; got 'list'\."),
        (lambda d: {**d, "format": "other"}, r"must be an object with \"format\": \"bnrobotics\.network\"; got 'other'\."),
        (lambda d: {k: v for k, v in d.items() if k != "tables"}, r"A network JSON must have a list 'tables'; got NoneType\."),
        (lambda d: {**d, "regulators": "x"}, r"A network JSON must have a list 'regulators'; got str\."),
        (lambda d: {**d, "n": 4}, r"The network JSON says n=4 but lists 3 regulator lists\."),
        (lambda d: {**d, "tables": [AND, OR]}, r"The 'tables' parameter must have one table per node \(3\); got 2\."),
        (lambda d: {**d, "tables": [AND, OR, [0, 1]]}, r"The truth table of node 2 must have 2\*\*k = 4 entries \(k = 2 regulators\); got 2\."),
        (lambda d: {**d, "regulators": [[1, 2], [0, 2], [0, 7]]}, r"Regulator index of node 2 must be in \[0, 2\]; got 7\."),
        (lambda d: {**d, "regulators": [[1, 2], [0, 2], 5]}, r"The regulators of node 2 must be a sequence of ints; got 5\."),
        (lambda d: {**d, "names": 5}, r"A network JSON has a field of the wrong type"),
        (lambda d: {**d, "names": ["a", "b"]}, r"The 'names' parameter must have 3 entries; got 2\."),
        (lambda d: {**d, "inputs": [3]}, r"The 'inputs' node index must be in \[0, 2\]; got 3\."),
        (lambda d: {**d, "inputs": None}, r"A network JSON has a field of the wrong type"),
    ],
)
def test_bad_json_network(mutate, pattern):
    with pytest.raises(NetworkFormatError, match=pattern) as info:
        network_from_dict(mutate(good_dict()))
    assert isinstance(info.value, ValueError) and isinstance(info.value, BNRoboticsError)


def test_bad_json_text():
    with pytest.raises(NetworkFormatError, match=r"Not valid JSON: Expecting"):
        from_json("{not json")


def test_json_roles_of_the_wrong_type_raise_network_format_error():
    with pytest.raises(NetworkFormatError):
        network_from_dict({**good_dict(), "inputs": "ab"})


def test_json_metadata_of_the_wrong_type_raises_network_format_error():
    with pytest.raises(NetworkFormatError):
        network_from_dict({**good_dict(), "metadata": "xy"})


def test_bnet_round_trip_never_silently_changes_a_function():
    net = BooleanNetwork([(1,), (0,)], [[0, 1], [1, 0]], names=["TRUE", "x"])
    # a node named like a .bnet constant cannot be written: refused, never written as the constant
    with pytest.raises(NetworkFormatError, match=r"Node name 'TRUE' cannot be written to \.bnet \(expected an identifier other than true/false\)\."):
        to_bnet(net)
    ok = BooleanNetwork([(1,), (0,)], [[0, 1], [1, 0]], names=["TRUE_", "x"])
    assert from_bnet(to_bnet(ok)) == ok
