"""A self-contained HTML player for PNG frames: no server, no network, no external file.

matplotlib's ``to_jshtml`` links its button icons from a CDN, so a page made with it shows
broken controls offline. This one inlines every frame as a base64 PNG and draws its own
controls (a play/pause button, a slider, a frame counter) in plain HTML and JavaScript.
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence

_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ font-family: sans-serif; margin: 12px; background: #fff; color: #222; }}
#frame {{ display: block; max-width: 100%; height: auto; border: 1px solid #ccc; }}
#controls {{ display: flex; align-items: center; gap: 10px; margin-top: 8px; }}
#play {{ font-size: 16px; min-width: 90px; padding: 6px 12px; background: #123456; color: #fff;
        border: none; border-radius: 4px; cursor: pointer; }}
#slider {{ flex: 1; }}
#label {{ font-family: monospace; min-width: 150px; }}
</style>
</head>
<body>
<h3>{title}</h3>
<img id="frame" alt="frame 1 of {n}" src="data:image/png;base64,{first}">
<div id="controls">
<button id="play" type="button">&#9654; Play</button>
<input id="slider" type="range" min="0" max="{last}" value="0" step="1" aria-label="frame">
<span id="label">frame 1 / {n}</span>
</div>
<p>{caption}</p>
<script>
const frames = {frames};
const fps = {fps};
const img = document.getElementById("frame");
const slider = document.getElementById("slider");
const label = document.getElementById("label");
const button = document.getElementById("play");
let i = 0, timer = null;
function show(k) {{
  i = k;
  img.src = "data:image/png;base64," + frames[i];
  slider.value = i;
  label.textContent = "frame " + (i + 1) + " / " + frames.length;
}}
function stop() {{ clearInterval(timer); timer = null; button.innerHTML = "&#9654; Play"; }}
function play() {{
  if (i >= frames.length - 1) show(0);
  button.innerHTML = "&#10074;&#10074; Pause";
  timer = setInterval(function () {{
    if (i >= frames.length - 1) {{ stop(); return; }}
    show(i + 1);
  }}, 1000 / fps);
}}
button.addEventListener("click", function () {{ if (timer) stop(); else play(); }});
slider.addEventListener("input", function () {{ stop(); show(parseInt(slider.value, 10)); }});
</script>
</body>
</html>
"""


def player_html(pngs: Sequence[bytes], *, fps: float, title: str, caption: str = "") -> str:
    """Return a self-contained HTML page that plays ``pngs`` (encoded PNG files) at ``fps`` frames per second."""
    if not pngs:
        raise ValueError("player_html: no frames")
    b64 = [base64.b64encode(p).decode("ascii") for p in pngs]
    return _PAGE.format(
        title=html.escape(title),
        caption=html.escape(caption),
        n=len(b64),
        last=len(b64) - 1,
        first=b64[0],
        frames=json.dumps(b64),
        fps=float(fps),
    )
