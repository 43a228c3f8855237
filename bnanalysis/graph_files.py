"""GraphML and node-link JSON of a directed multigraph given as plain records, without networkx.

An analysis writes its attractor graphs (``transitions.graphml``, ``perturbations.graphml`` and their
JSON twins) through these functions, so that a small analysis need not import networkx (a third of
a second).  The bytes are those of ``networkx.write_graphml_xml`` and ``networkx.node_link_data``
for the same graph (tested): keys ``d0, d1, ...`` numbered in the order networkx meets them (graph
attributes, then nodes, then edges), written newest first, attribute types from the Python type of
each value (``int`` -> ``long``, ``float`` -> ``double``, ``bool`` -> ``boolean``, ``str`` ->
``string``), values as ``str(value)``, indented by two spaces.

A graph here is ``(graph_attrs, nodes, edges)``: ``nodes`` a list of ``(node_id, attrs)`` and
``edges`` a list of ``(source_id, target_id, key, attrs)``, ids and keys as strings, in the order
networkx would list them (nodes in insertion order; edges by source node, then target in insertion
order, then key).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

__all__ = ["Records", "records_of", "graphml_bytes", "node_link_dict"]

Records = tuple[Mapping[str, Any], Sequence[tuple[str, Mapping[str, Any]]], Sequence[tuple[str, str, str, Mapping[str, Any]]]]

_NS = {
    "xmlns": "http://graphml.graphdrawing.org/xmlns",
    "xmlns:xsi": "http://www.w3.org/2001/XMLSchema-instance",
    "xsi:schemaLocation": "http://graphml.graphdrawing.org/xmlns http://graphml.graphdrawing.org/xmlns/1.0/graphml.xsd",
}


def _xml_type(value) -> str:
    t = type(value)
    if t is bool:
        return "boolean"
    if t is int:
        return "long"
    if t is float:
        return "double"
    if t is str:
        return "string"
    import numpy as np

    if isinstance(value, np.floating):
        return "float"
    if isinstance(value, np.integer):
        return "int"
    raise TypeError(f"GraphML does not support type {t} as data values.")


def _indent(elem, level: int = 0) -> None:
    """In-place pretty printing, as networkx's GraphML writer does it."""
    i = "\n" + level * "  "
    if len(elem):
        if not elem.text or not elem.text.strip():
            elem.text = i + "  "
        if not elem.tail or not elem.tail.strip():
            elem.tail = i
        for child in elem:
            _indent(child, level + 1)
        if not child.tail or not child.tail.strip():
            child.tail = i
    elif level and (not elem.tail or not elem.tail.strip()):
        elem.tail = i


def graphml_bytes(records: Records, *, directed: bool = True) -> bytes:
    """The GraphML document (utf-8, with its XML declaration) of a multigraph given as records."""
    import io
    from xml.etree.ElementTree import Element, ElementTree

    graph_attrs, nodes, edges = records
    root = Element("graphml", dict(_NS))
    keys: dict[tuple[str, str, str], str] = {}
    pending: list[tuple[Element, str, str, Any]] = []
    graph = Element("graph", edgedefault="directed" if directed else "undirected")
    pending += [(graph, "graph", str(k), v) for k, v in graph_attrs.items()]
    for node_id, attrs in nodes:  # nodes and edges first: a graph's own data elements come after them
        el = Element("node", id=str(node_id))
        pending += [(el, "node", str(k), v) for k, v in attrs.items()]
        graph.append(el)
    for u, v, key, attrs in edges:
        el = Element("edge", source=str(u), target=str(v), id=str(key))
        pending += [(el, "edge", str(k), w) for k, w in attrs.items()]
        graph.append(el)
    for el, scope, name, value in pending:
        kk = (name, _xml_type(value), scope)
        if kk not in keys:
            keys[kk] = f"d{len(keys)}"
            root.insert(0, Element("key", {"id": keys[kk], "for": scope, "attr.name": name, "attr.type": kk[1]}))
        data = Element("data", key=keys[kk])
        data.text = str(value)
        el.append(data)
    root.append(graph)
    _indent(root)
    buf = io.BytesIO()
    ElementTree(root).write(buf, encoding="utf-8", xml_declaration=True)
    return buf.getvalue()


def node_link_dict(records: Records, *, directed: bool = True) -> dict[str, Any]:
    """``networkx.node_link_data(G, edges="edges")`` of the multigraph given as records."""
    graph_attrs, nodes, edges = records
    return {
        "directed": directed,
        "multigraph": True,
        "graph": dict(graph_attrs),
        "nodes": [{**attrs, "id": node_id} for node_id, attrs in nodes],
        "edges": [{**attrs, "source": u, "target": v, "key": key} for u, v, key, attrs in edges],
    }


def records_of(graph, node_id=str) -> Records:
    """The records of a networkx multigraph, node ids through ``node_id`` (graphs' ``node_default``/``edge_default`` left out)."""
    attrs = {k: v for k, v in graph.graph.items() if k not in ("node_default", "edge_default")}
    nodes = [(node_id(n), d) for n, d in graph.nodes(data=True)]
    edges = [(node_id(u), node_id(v), str(k), d) for u, v, k, d in graph.edges(keys=True, data=True)]
    return attrs, nodes, edges
