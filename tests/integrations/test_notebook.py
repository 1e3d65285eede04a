"""Jupyter (issue 24): a real notebook run by nbclient on an ipykernel kernel shows a render
without an output as an inline H.264 video and a contact sheet as a PNG, and writes nothing."""

from __future__ import annotations

import base64
import io
import os

import av
import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")


def test_a_notebook_shows_a_render_and_a_sheet_inline(tmp_path):
    nb = nbformat.v4.new_notebook()
    nb.cells = [
        nbformat.v4.new_code_cell("import motionfx\nresult = motionfx.render('zoom-in')\nresult"),
        nbformat.v4.new_code_cell("motionfx.contact_sheet('zoom-in', columns=4)"),
    ]
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    video, sheet = (cell.outputs[0]["data"] for cell in nb.cells)
    html = video["text/html"]
    assert html.startswith("<video ") and "data:video/mp4;base64," in html
    data = base64.b64decode(html.split("base64,")[1].split('"')[0])
    with av.open(io.BytesIO(data)) as container:
        assert sum(1 for _ in container.decode(video=0)) == 16
    png = base64.b64decode(sheet["image/png"])
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert os.listdir(tmp_path) == []  # no out/ in the notebook's folder
