"""Charts as inline SVG, rendered offline from Vega-Lite specs by vl-convert, and the offline HTML template for
`dvc plots show` (its default template loads Vega from a CDN)."""

from __future__ import annotations

from pathlib import Path

import vl_convert

from pipeline.core import atomic

_SCHEMA = "https://vega.github.io/schema/vega-lite/v5.json"  # an identifier in the spec, never fetched


def svg(spec: dict) -> str:
    """The SVG markup of a Vega-Lite spec."""
    return vl_convert.vegalite_to_svg({"$schema": _SCHEMA, **spec})


def line_chart(rows: list[dict], x: str, y: str, color: str, title: str, log_y: bool = False) -> str:
    """SVG lines of y against x, one per value of color."""
    scale = {"type": "log"} if log_y else {}
    return svg({"title": title, "width": 420, "height": 220, "data": {"values": rows}, "mark": "line",
                "encoding": {"x": {"field": x, "type": "quantitative"},
                             "y": {"field": y, "type": "quantitative", "scale": scale},
                             "color": {"field": color, "type": "nominal"}}})


def curve_chart(rows: list[dict], x: str, y: str, low: str, high: str, color: str, title: str,
                axes: tuple[str, str]) -> str:
    """SVG lines with points and interval bars (low to high) of y against x on a log axis, one per color; axes:
    the x and y titles."""
    xs = sorted({r[x] for r in rows})
    enc = {"x": {"field": x, "type": "quantitative", "title": axes[0], "axis": {"values": xs},
                 "scale": {"type": "log", "domain": [xs[0] / 1.25, xs[-1] * 1.25]}},
           "color": {"field": color, "type": "nominal", "title": None}}
    return svg({"title": title, "width": 420, "height": 240, "data": {"values": rows}, "layer": [
        {"mark": {"type": "line", "point": True}, "encoding": {**enc, "y": {
            "field": y, "type": "quantitative", "title": axes[1], "scale": {"zero": False}}}},
        {"mark": "rule", "encoding": {**enc, "y": {"field": low, "type": "quantitative"}, "y2": {"field": high}}}]})


def stacked_bars(rows: list[dict], x: str, y: str, color: str, title: str) -> str:
    """SVG bars of y per x, stacked by color."""
    return svg({"title": title, "width": 420, "height": 220, "data": {"values": rows}, "mark": "bar",
                "encoding": {"x": {"field": x, "type": "nominal", "sort": None},
                             "y": {"field": y, "type": "quantitative"},
                             "color": {"field": color, "type": "nominal"}}})


def dvc_plots_template() -> str:
    """An HTML template for `dvc plots show --html-template` with Vega, Vega-Lite and Vega-Embed inline."""
    bundle = vl_convert.javascript_bundle("window.vegaEmbed = vegaEmbed;").replace("</script", "<\\/script")
    head = '<!DOCTYPE html>\n<html>\n<head>\n<meta charset="utf-8">\n<title>grasplat plots</title>\n'
    body = "</head>\n<body>\n{plot_divs}\n</body>\n</html>\n"
    return f'{head}<script type="text/javascript">\n{bundle}\n</script>\n{body}'


def write_dvc_plots_template(path: Path) -> None:
    """Write the offline template to path (atomically)."""
    atomic.write_text(path, dvc_plots_template())
