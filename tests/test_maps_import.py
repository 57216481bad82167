"""Map import: map_server YAML + PGM, OccupancyGrid JSON, GeoJSON, and their bad inputs."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from shapely.geometry import Point as ShapelyPoint
from shapely.geometry import Polygon as ShapelyPolygon

from tcfpp_core.exceptions import InvalidProblem
from tcfpp_core.maps.mapio import (
    GridImportParams,
    OccupancyGrid,
    grid_to_map,
    import_json,
    import_map_server,
)
from tcfpp_core.maps.mapio.mapserver import read_pgm
from tcfpp_core.problem import Frame, problem_from_dict

DATA = Path(__file__).parent / "data" / "maps"
YAML = (DATA / "tb3_sandbox.yaml").read_text()
PGM = (DATA / "tb3_sandbox.pgm").read_bytes()


def _pgm(rows: list[list[int]]) -> bytes:
    h, w = len(rows), len(rows[0])
    return f"P5\n# test\n{w} {h}\n255\n".encode() + bytes(v for r in rows for v in r)


def _yaml(**kw: object) -> str:
    base = {
        "image": "m.pgm",
        "resolution": 0.1,
        "origin": "[0.0, 0.0, 0.0]",
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    base.update(kw)
    return "\n".join(f"{k}: {v}" for k, v in base.items() if v is not None) + "\n"


def test_sandbox_has_a_boundary_nine_pillars_and_its_origin() -> None:
    imp = import_map_server(YAML, PGM)
    m = imp.map
    assert m["frame"] == {"frame_id": "map", "origin": [-10.0, -10.0, 0.0]}
    assert math.isclose(m["width"], 384 * 0.05) and math.isclose(m["height"], 384 * 0.05)
    assert len(m["obstacles"]) == 9
    assert [o["id"] for o in imp.obstacles] == list(range(1, 10))
    # the pillars form a 3 x 3 lattice about the map frame's origin, ~1.1 m apart
    anchors = np.array([o["anchor"] for o in imp.obstacles])
    assert np.all(np.abs(anchors) < 1.4)
    assert (
        sorted(np.round(anchors[:, 0] / 1.1).astype(int).tolist()) == [-1] * 3 + [0] * 3 + [1] * 3
    )
    # the hexagonal arena: a boundary polygon far smaller than the 19.2 m square image
    b = ShapelyPolygon(m["boundary"])
    assert 15.0 < b.area < 25.0
    # every pillar lies inside the boundary
    for o in m["obstacles"]:
        assert b.contains(ShapelyPolygon(o["vertices"]))
    assert imp.source["unknown_cells"] > 100_000


def test_every_blocked_cell_is_inside_an_obstacle_or_outside_the_boundary() -> None:
    imp = import_map_server(YAML, PGM)
    m = imp.map
    pixels, _ = read_pgm(PGM)
    grid = pixels[::-1]  # row 0 at the origin
    free = grid >= 254  # 254 free; 0 occupied and 205 unknown are blocked
    b = ShapelyPolygon(m["boundary"])
    obs = [ShapelyPolygon(o["vertices"]) for o in m["obstacles"]]
    iy, ix = np.nonzero(~free)
    res = 0.05
    # cell corners: a blocked cell is covered when all four corners are not strictly inside
    # the free region (boundary minus obstacles)
    checked = 0
    for i, j in zip(iy.tolist(), ix.tolist(), strict=True):
        cx, cy = (j + 0.5) * res, (i + 0.5) * res
        p = ShapelyPoint(cx, cy)
        if not b.contains(p):
            continue
        checked += 1
        assert any(o.covers(p) for o in obs), (i, j)
    assert checked > 50  # the pillars' cells


def test_a_single_cell_pillar_survives_the_default_and_min_area_drops_it() -> None:
    data = np.zeros((20, 20), dtype=np.int8)
    data[10, 10] = 100
    data[2:5, 3:9] = 100
    imp = grid_to_map(OccupancyGrid(data, 0.1))
    assert "boundary" not in imp.map  # the whole grid is free: the box is the only wall
    kinds = [o["type"] for o in imp.map["obstacles"]]
    assert kinds == ["rectangle", "rectangle"]  # exact cells, ids from the origin's row up
    first, second = imp.map["obstacles"]
    assert first["min"] == pytest.approx([0.3, 0.2]) and first["max"] == pytest.approx([0.9, 0.5])
    assert second["min"] == pytest.approx([1.0, 1.0]) and second["max"] == pytest.approx([1.1, 1.1])
    dropped = grid_to_map(OccupancyGrid(data, 0.1), GridImportParams(min_obstacle_area=0.02))
    assert len(dropped.map["obstacles"]) == 1 and dropped.source["dropped_obstacles"] == 1


def test_unknown_cells_are_obstacles_unless_asked() -> None:
    rows = [[254] * 10 for _ in range(10)]
    for r in range(4, 6):
        for c in range(4, 6):
            rows[r][c] = 205  # unknown
    blocked = import_map_server(_yaml(), _pgm(rows))
    assert len(blocked.map["obstacles"]) == 1
    free = import_map_server(_yaml(), _pgm(rows), GridImportParams(unknown_is_free=True))
    assert free.map["obstacles"] == []


@pytest.mark.parametrize(
    ("mode", "negate", "value", "expected"),
    [
        ("trinary", 0, 0, 100),
        ("trinary", 0, 254, 0),
        ("trinary", 0, 205, -1),
        ("trinary", 1, 254, 100),
        ("scale", 0, 128, round((1 - 128 / 255 - 0.196) / (0.65 - 0.196) * 100)),
        ("raw", 0, 42, 42),
        ("raw", 0, 200, -1),
    ],
)
def test_modes_follow_map_server(mode: str, negate: int, value: int, expected: int) -> None:
    from tcfpp_core.maps.mapio import read_map_server

    grid, _ = read_map_server(_yaml(mode=mode, negate=negate), _pgm([[value, value]]))
    assert grid.data.tolist() == [[expected, expected]]


def test_image_rows_are_flipped_and_the_origin_yaw_is_kept() -> None:
    from tcfpp_core.maps.mapio import read_map_server

    grid, _ = read_map_server(_yaml(origin="[1.0, 2.0, 0.5]"), _pgm([[0, 0], [254, 254]]))
    assert grid.data.tolist() == [[0, 0], [100, 100]]  # the image's top row is the last
    assert grid.frame == Frame("map", 1.0, 2.0, 0.5)


@pytest.mark.parametrize(
    ("yaml_text", "image", "field"),
    [
        (_yaml(resolution=None), _pgm([[254]]), "resolution"),
        (_yaml(resolution=-1), _pgm([[254]]), "resolution"),
        (_yaml(origin=None), _pgm([[254]]), "origin"),
        (_yaml(image=None), _pgm([[254]]), "image"),
        (_yaml(mode="fancy"), _pgm([[254]]), "mode"),
        (_yaml(), b"P5\n4 4\n255\n" + bytes(5), "image"),  # truncated
        (_yaml(), b"P5\n4 4", "image"),  # truncated header
        (_yaml(), b"\x89PNG....", "image"),
        (_yaml(), b"P5\n5000 5000\n255\n", "image"),  # beyond the documented limit
        ("- just\n- a list\n", _pgm([[254]]), "yaml"),
    ],
)
def test_bad_map_server_input_names_the_field(yaml_text: str, image: bytes, field: str) -> None:
    with pytest.raises(InvalidProblem) as err:
        import_map_server(yaml_text, image)
    assert err.value.field == field


def _grid_msg(w: int, h: int, data: list[int], yaw: float = 0.0) -> dict[str, object]:
    return {
        "header": {"frame_id": "map"},
        "info": {
            "resolution": 0.5,
            "width": w,
            "height": h,
            "origin": {
                "position": {"x": 3.0, "y": -1.0, "z": 0.0},
                "orientation": {"x": 0.0, "y": 0.0, "z": math.sin(yaw / 2), "w": math.cos(yaw / 2)},
            },
        },
        "data": data,
    }


def test_occupancy_grid_json_rows_start_at_the_origin() -> None:
    data = [0] * 64
    data[8 * 1 + 2] = 100  # row 1 (from the origin), column 2
    imp = import_json(_grid_msg(8, 8, data, yaw=0.3))
    (ob,) = imp.map["obstacles"]
    assert ob["type"] == "rectangle"
    assert ob["min"] == pytest.approx([1.0, 0.5]) and ob["max"] == pytest.approx([1.5, 1.0])
    fr = imp.map["frame"]
    assert fr["frame_id"] == "map" and fr["origin"][:2] == [3.0, -1.0]
    assert math.isclose(fr["origin"][2], 0.3)


@pytest.mark.parametrize(
    ("doc", "field"),
    [
        (_grid_msg(4, 4, [0] * 15), "data"),
        (_grid_msg(4, 4, [0] * 15 + [101]), "data[15]"),
        ({"info": {"width": 4, "height": 4}, "data": [0] * 16}, "info.resolution"),
        ({"info": {"resolution": 0.1, "width": 0, "height": 4}, "data": []}, "info.width"),
        ({"what": 1}, "type"),
        (
            {"type": "FeatureCollection", "features": [{"geometry": {"type": "Point"}}]},
            "features[0].geometry.type",
        ),
    ],
)
def test_bad_json_maps_name_the_field(doc: dict[str, object], field: str) -> None:
    with pytest.raises(InvalidProblem) as err:
        import_json(doc)
    assert err.value.field == field


def test_geojson_boundary_holes_and_obstacles() -> None:
    ring = [[10.0, 10.0], [20.0, 10.0], [20.0, 18.0], [10.0, 18.0], [10.0, 10.0]]
    hole = [[12.0, 12.0], [13.0, 12.0], [13.0, 13.0], [12.0, 13.0], [12.0, 12.0]]
    box = [[15.0, 14.0], [17.0, 14.0], [17.0, 15.0], [15.0, 15.0], [15.0, 14.0]]
    doc = {
        "type": "FeatureCollection",
        "features": [
            {
                "type": "Feature",
                "properties": {"role": "boundary"},
                "geometry": {"type": "Polygon", "coordinates": [ring, hole]},
            },
            {
                "type": "Feature",
                "properties": {},
                "geometry": {"type": "MultiPolygon", "coordinates": [[box]]},
            },
        ],
    }
    imp = import_json(doc)
    assert imp.map["frame"]["origin"] == [10.0, 10.0, 0.0]
    assert len(imp.map["obstacles"]) == 2
    assert imp.obstacles[0]["anchor"] == [12.5, 12.5]
    p = problem_from_dict(
        {
            "map": imp.map,
            "robot": {"radius": 0.3},
            "start": {"x": 11.0, "y": 16.0},
            "goal": {"x": 19.0, "y": 11.0},
            "cable": {"base": [11.0, 17.0], "length": 30.0},
        }
    )
    assert p.start.xy == (1.0, 6.0)  # the grid frame starts at the box's corner
    with pytest.raises(InvalidProblem) as err:
        problem_from_dict(
            {
                "map": imp.map,
                "start": {"x": 5.0, "y": 5.0},  # outside the boundary
                "goal": {"x": 19.0, "y": 11.0},
                "cable": {"base": [11.0, 17.0], "length": 30.0},
            }
        )
    assert err.value.field == "start"


def test_rays_end_where_they_meet_the_boundary() -> None:
    from tcfpp_core.homotopy.signature import h_signature
    from tcfpp_core.problem import map_from_dict

    # a C-shaped free space (a wall juts in from the right between y = 4 and 6) with one
    # obstacle in the lower arm: its ray leaves the free space at y = 4 and would come back
    # into the upper arm at y = 6
    wmap = map_from_dict(
        {
            "width": 10,
            "height": 10,
            "obstacles": [{"type": "rectangle", "min": [5, 1], "max": [6, 2]}],
            "boundary": [[0, 0], [10, 0], [10, 4], [2, 4], [2, 6], [10, 6], [10, 10], [0, 10]],
        }
    )
    (anchor,) = wmap.anchors
    assert tuple(anchor) == (5.5, 1.5) and anchor.top == pytest.approx(4.0)
    assert h_signature([(4, 3), (7, 3)], wmap.anchors) == (1,)  # above the obstacle
    assert h_signature([(4, 8), (7, 8)], wmap.anchors) == ()  # in the upper arm: no ray
    # a loop round the obstacle through the lower arm only still winds once
    loop = [(4, 3), (7, 3), (7, 0.5), (4, 0.5), (4, 3)]
    assert h_signature(loop, wmap.anchors) == (1,)
