"""Pictures of problems, paths and tracking traces (headless matplotlib, Agg canvas).

matplotlib is imported only inside the drawing functions, so importing this package
costs nothing and the core stays free of plotting at module level.
"""

from tcfpp_core.viz.render import (
    IMAGE_FORMATS,
    RenderOptions,
    TraceView,
    render_image,
    render_map_image,
    render_png,
    trace_from_dict,
)

__all__ = [
    "IMAGE_FORMATS",
    "RenderOptions",
    "TraceView",
    "render_image",
    "render_map_image",
    "render_png",
    "trace_from_dict",
]
