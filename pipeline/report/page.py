"""HTML building blocks of the self-contained report: escaped text, tables, images embedded as data URIs."""

from __future__ import annotations

import base64
import html
import io
import math
from pathlib import Path

import numpy as np
from PIL import Image

from pipeline.core import atomic

STYLE = """body{font-family:sans-serif;margin:2em auto;max-width:1200px;color:#222}
table{border-collapse:collapse;margin:0.5em 0;display:block;overflow-x:auto;max-width:100%}
td,th{border:1px solid #ccc;padding:3px 8px;text-align:right}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}.note{color:#666;font-size:90%}
figure{display:inline-block;margin:4px;text-align:center;font-size:80%}figure img{display:block;cursor:zoom-in}
figure img:focus{position:fixed;inset:0;margin:auto;width:min(90vw,90vh);height:auto;max-height:90vh;
object-fit:contain;z-index:10;cursor:zoom-out;image-rendering:pixelated;background:#fff;outline:none;
box-shadow:0 0 0 100vmax rgba(0,0,0,0.7)}
.object{border-top:1px solid #ddd;padding:6px 0}nav a{margin-right:1em}"""  # a clicked image fills the view


def text(value: object) -> str:
    """HTML-escaped text."""
    return html.escape(str(value))


def number(value: object, digits: int = 2) -> str:
    """A number with digits decimals, an en dash when missing or not finite."""
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "&ndash;"
    return f"{value:.{digits}f}" if isinstance(value, float) else text(value)


def table(header: list[str], rows: list[list[object]], digits: int = 2) -> str:
    """An HTML table; floats get digits decimals."""
    head = "".join(f"<th>{text(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{number(v, digits)}</td>" for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def png_uri(png: bytes) -> str:
    """A data URI of PNG bytes."""
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def _uint8(array: np.ndarray) -> np.ndarray:
    return array if array.dtype == np.uint8 else (np.clip(array, 0, 1) * 255).round().astype(np.uint8)


def animated_png(frames: np.ndarray, frame_ms: int = 150) -> bytes:
    """An animated PNG (APNG, looping; every browser plays it, no script) of frames [F, H, W, 3]."""
    images = [Image.fromarray(_uint8(f)) for f in frames]
    buf = io.BytesIO()
    images[0].save(buf, format="PNG", save_all=True, append_images=images[1:], duration=frame_ms, loop=0)
    return buf.getvalue()


def image(source: np.ndarray | Path | bytes, caption: str = "", width: int | None = None) -> str:
    """A captioned figure of an image array [H, W, 3] (uint8, or float in [0, 1]; [F, H, W, 3]: an animation),
    PNG file or PNG bytes."""
    if isinstance(source, np.ndarray):
        png = animated_png(source) if source.ndim == 4 else atomic.png_bytes(_uint8(source))
    else:
        png = source if isinstance(source, bytes) else Path(source).read_bytes()
    size = f' width="{width}"' if width else ""
    return f'<figure><img src="{png_uri(png)}"{size} alt="{text(caption)}" tabindex="0">{text(caption)}</figure>'


def section(anchor: str, title: str, body: str) -> str:
    """A titled section with an anchor for the table of contents."""
    return f'<section id="{anchor}"><h2>{text(title)}</h2>\n{body}\n</section>'


def document(title: str, sections: list[tuple[str, str, str]]) -> str:
    """The whole page: title, contents links and the (anchor, title, body) sections."""
    nav = "".join(f'<a href="#{a}">{text(t)}</a>' for a, t, _ in sections)
    parts = "\n".join(section(a, t, b) for a, t, b in sections)
    return (f"<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{text(title)}</title>\n"
            f"<style>{STYLE}</style>\n</head>\n<body>\n<h1>{text(title)}</h1>\n<nav>{nav}</nav>\n"
            "<p class=\"note\">Click an image to enlarge it; click anywhere else to put it back.</p>\n"
            f"{parts}\n"
            "</body>\n</html>\n")
