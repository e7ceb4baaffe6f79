"""Writes the malformed inputs of this folder (run once; the files are committed as written).

Each file breaks one rule of its format; tests/test_io_malformed.py states the exact line and
message every one must give (exit code 2). ``good.14`` is the valid 3 x 3 grid they derive
from: 9 nodes, 8 triangles, open boundary 3-6-9, land boundary 9-8-7-4-1-2-3.
"""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent

NODES = [f"{1 + i + 3 * j} {float(i)} {float(j)} {10.0 + i + j}" for j in range(3)
         for i in range(3)]
ELEMS = []
for j in range(2):
    for i in range(2):
        a = 1 + i + 3 * j
        b, c, d = a + 1, a + 4, a + 3
        ELEMS += [(a, b, c), (a, c, d)]
ELEM_LINES = [f"{k + 1} 3 {a} {b} {c}" for k, (a, b, c) in enumerate(ELEMS)]
BOUND = ["1 = Number of open boundaries", "3 = Total number of open boundary nodes",
         "3 = Number of nodes for open boundary 1", "3", "6", "9",
         "1 = Number of land boundaries", "7 = Total number of land boundary nodes",
         "7 0 = Number of nodes for land boundary 1", "9", "8", "7", "4", "1", "2", "3"]


def fort14(nodes=NODES, elems=ELEM_LINES, bound=BOUND, head=None, title="good grid"):
    head = head or f"{len(elems)} {len(nodes)}"
    return "\n".join([title, head, *nodes, *elems, *bound]) + "\n"


def main() -> None:
    w = {}
    w["good.14"] = fort14()
    w["empty.14"] = ""
    w["empty_mesh.14"] = "no nodes\n0 0\n"
    w["truncated.14"] = fort14()[: fort14().index("6 3 ")]
    w["truncated_boundary.14"] = "\n".join(fort14().splitlines()[:24]) + "\n"
    w["np_larger.14"] = fort14(head="8 10")
    w["np_smaller.14"] = fort14(head="8 8")
    w["ne_larger.14"] = fort14(head="9 9")
    w["ne_smaller.14"] = fort14(head="7 9")
    n = list(NODES)
    n[4] = "5 1.0 abc 12.0"
    w["non_numeric.14"] = fort14(nodes=n)
    n = list(NODES)
    n[2] = "3 2.0 nan 12.0"
    w["nan.14"] = fort14(nodes=n)
    n = list(NODES)
    n[6] = "7 0.0 2.0 inf"
    w["inf.14"] = fort14(nodes=n)
    n = list(NODES)
    n[5] = "2 2.0 1.0 13.0"
    w["duplicate_label.14"] = fort14(nodes=n)
    e = list(ELEM_LINES)
    e[3] = "4 3 2 99 5"
    w["missing_node.14"] = fort14(elems=e)
    b = list(BOUND)
    b[4] = "66"
    w["boundary_missing_node.14"] = fort14(bound=b)
    # cell (0, 0) as one quadrilateral: split on its 1-5 diagonal it is good.14 again
    quads = ["1 4 1 2 5 4"] + [f"{k + 2} {x.split(' ', 1)[1]}"
                               for k, x in enumerate(ELEM_LINES[2:])]
    w["mixed_elements.gr3"] = fort14(elems=quads, head="7 9")
    w["huge_count.14"] = fort14(head="2000000000 1500000000")
    w["huge_boundary_count.14"] = fort14(bound=[*BOUND[:2], "2000000000 = nodes", *BOUND[3:]])
    # valid variants that must read exactly like good.14
    w["crlf.14"] = fort14().replace("\n", "\r\n")
    w["tabs.14"] = fort14().replace(" ", "\t")
    w["comments.14"] = fort14(nodes=[x + " ! node" for x in NODES],
                              elems=[x + "  ! element" for x in ELEM_LINES],
                              head="8 9 ! NE NP")
    w["crlf_bad.14"] = fort14(nodes=[*NODES[:4], "5 1.0 1,0 12.0", *NODES[5:]]).replace(
        "\n", "\r\n")
    # Triangle .node/.ele: the .node numbers from 1, the .ele from 0
    w["zero_based.node"] = "4 2 1 0\n1 0 0 5\n2 1 0 6\n3 1 1 7\n4 0 1 8\n"
    w["zero_based.ele"] = "2 3 0\n1 0 1 2\n2 0 2 3\n"
    # SMS 2dm
    nd = [f"ND {x}" for x in NODES]
    e3 = [f"E3T {k + 1} {a} {b} {c} 1" for k, (a, b, c) in enumerate(ELEMS)]
    w["good.2dm"] = "\n".join(["MESH2D", *e3, *nd]) + "\n"
    w["mixed_quad.2dm"] = "\n".join(["MESH2D", *e3[:6], "E4Q 7 5 6 9 8 1", *nd]) + "\n"
    w["line_element.2dm"] = "\n".join(["MESH2D", *e3, "E2L 9 1 2 1", *nd]) + "\n"
    w["missing_node.2dm"] = "\n".join(["MESH2D", *e3[:7], "E3T 8 5 6 42 1", *nd]) + "\n"
    w["empty.2dm"] = "MESH2D\n"
    w["truncated.asc"] = ("ncols 3\nnrows 3\nxllcorner 0\nyllcorner 0\ncellsize 1\n"
                          "1 2 3\n4 5 6\n")
    w["huge.asc"] = ("ncols 100000\nnrows 100000\nxllcorner 0\nyllcorner 0\ncellsize 1\n"
                     "1 2 3\n")
    for name, text in w.items():
        (HERE / name).write_bytes(text.encode())


if __name__ == "__main__":
    main()
