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


# One colour per loss term in every chart (the loss terms and the gradient shares alike).
TERM_COLOURS = {"mano": "#e15759", "joints2d": "#f28e2b", "img": "#4e79a7", "total": "#444444", "verts": "#76b7b2",
                "joints": "#59a14f", "pose": "#edc948", "transl": "#b07aa1", "reg": "#ff9da7"}


def _colour(rows: list[dict], field: str, legend: str, palette: dict[str, str] | None) -> dict:
    """The colour encoding of field; with palette, each value keeps its colour whatever else is drawn."""
    enc = {"field": field, "type": "nominal", "title": legend, "legend": {"labelLimit": 0}}
    if palette:
        present = {r[field] for r in rows}
        domain = [k for k in palette if k in present] + sorted(present - set(palette))
        enc["scale"] = {"domain": domain, "range": [palette.get(k, "#999999") for k in domain]}
    return enc


def line_chart(rows: list[dict], x: str, y: str, color: str, title: str, log_y: bool = False,
               axes: tuple[str, str] = ("step", "value"), legend: str | None = None,
               palette: dict[str, str] | None = None) -> str:
    """SVG lines of y against x, one per value of color (coloured by palette where given); axes: the titles."""
    scale = {"type": "log"} if log_y else {}
    return svg({"title": title, "width": 420, "height": 220, "data": {"values": rows}, "mark": "line",
                "encoding": {"x": {"field": x, "type": "quantitative", "title": axes[0]},
                             "y": {"field": y, "type": "quantitative", "scale": scale, "title": axes[1]},
                             "color": _colour(rows, color, legend, palette)}})


def loss_chart(rows: list[dict], schedule: list[dict], title: str) -> str:
    """SVG loss terms (rows: step, value, series) on a log axis, each in its TERM_COLOURS colour, with the alpha
    schedule (schedule: step, value) dashed on its own axis at the right."""
    terms = {"mark": "line", "data": {"values": rows}, "encoding": {
        "x": {"field": "step", "type": "quantitative", "title": "step"},
        "y": {"field": "value", "type": "quantitative", "scale": {"type": "log"}, "title": "loss term"},
        "color": _colour(rows, "series", "term", TERM_COLOURS)}}
    alpha = {"mark": {"type": "line", "strokeDash": [4, 3], "color": "#000000"}, "data": {"values": schedule},
             "encoding": {"x": {"field": "step", "type": "quantitative"},
                          "y": {"field": "value", "type": "quantitative", "scale": {"domain": [0, 1]},
                                "title": "alpha (dashed)", "axis": {"orient": "right"}}}}
    return svg({"title": title, "width": 420, "height": 220, "layer": [terms, alpha] if schedule else [terms],
                "resolve": {"scale": {"y": "independent"}}})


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
