"""Homotopy-aware reference paths (paper §2.1, §4.1, §4.2).

* :mod:`~tcfpp_core.homotopy.signature`: the h-signature convention and its algebra;
* :mod:`~tcfpp_core.homotopy.visibility`: configuration-space visibility graphs (cached);
* :mod:`~tcfpp_core.homotopy.hsearch`: the default, complete class enumeration;
* :mod:`~tcfpp_core.homotopy.hgrid`: one class on a grid of the inflated map, with a soft
  clearance cost (the training guide, the Homotopic Dijkstra baseline);
* :mod:`~tcfpp_core.homotopy.yen`: the paper's Algorithm 1 (imports networkx; not
  imported here);
* :mod:`~tcfpp_core.homotopy.reference`: Algorithm 2, the reference path.
"""

from tcfpp_core.homotopy.hsearch import ClassPath, enumerate_classes, shortest_path_in_class
from tcfpp_core.homotopy.reference import (
    Candidate,
    HomotopyParams,
    ReferencePathResult,
    compute_reference_path,
)
from tcfpp_core.homotopy.signature import concat, h_signature, invert, reduce_word

__all__ = [
    "Candidate",
    "ClassPath",
    "HomotopyParams",
    "ReferencePathResult",
    "compute_reference_path",
    "concat",
    "enumerate_classes",
    "h_signature",
    "invert",
    "reduce_word",
    "shortest_path_in_class",
]
