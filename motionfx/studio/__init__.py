"""The studio: a preset authored live in the browser (``motionfx studio``).

A small Starlette app served by uvicorn on 127.0.0.1 (:mod:`.server`) with a page of plain
JavaScript served from the package (``static/``: no CDN, no build step), and the document
being edited, round-tripped by ruamel.yaml so that comments and key order survive an edit
(:mod:`.document`). Every preview is the real engine's render of the document as the loader
reads it, at preview size. It sits above ``workflows`` and below ``cli``: it may use every
layer of the engine, and only the command line uses it. Its dependencies are the optional
extra ``motionfx[studio]``.
"""
