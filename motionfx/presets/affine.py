"""A keyframe's general 2D affine motion (the paper's eq. 16 beyond its separable eq. 22):
``rotate``, ``shear``, the cross terms ``u2`` and ``v1`` and the ``center`` of the rotation
and shear, parsed beside its ``x`` and ``y`` flows and checked, keyframe by keyframe and
through the tweens that may bend them, against what the Green's filter's three-shear
decomposition takes (:func:`motionfx.engine.affine.affine_problem`), so that a bad preset is
refused when it loads, with the line of the keyframe, rather than when a frame renders."""

from __future__ import annotations

from yaml.nodes import Node, SequenceNode

from ..engine.flow import Flow1D
from .fields import MAX_OFFSET, _describe, _number
from .keyframes import Affine, Keyframe, compose_affine
from .loading import _Doc
from .schedule import EASES, _tween_affine, _tween_flow

#: The keyframe keys of the general affine flow (README "Rotation, shear and the full
#: eq. (16)").
AFFINE_KEYS = ("u2", "v1", "rotate", "shear", "center")

#: Largest |u2|, |v1| (dU/dy, dV/dx): as u1's upper bound, a point moves at most twice its
#: distance from the origin per frame.
MAX_CROSS = 2.0

#: Largest |shear| in degrees: tan(shear) stays finite; the decomposition refuses beyond about
#: 70.5° (a scale past u1's range), with the keyframe's line.
MAX_SHEAR = 89.0

#: The methods that can render a rotation or a shear
#: (:data:`motionfx.engine.baselines.AFFINE_METHODS`, not imported: it loads OpenCV).
AFFINE_METHODS = ("green", "exact", "freeman")


def affine_problem(A) -> str | None:
    """:func:`motionfx.engine.affine.affine_problem`, imported when first needed (the engine
    module loads NumPy, which ``motionfx --version`` does without)."""
    from ..engine.affine import affine_problem as problem

    return problem(A)


def parse_affine(
    doc: _Doc,
    keys: dict[str, tuple[Node, Node]],
    name: str,
    x: Flow1D | None,
    y: Flow1D | None,
    reference_size: tuple[int, int],
) -> Affine | None:
    """The :class:`Affine` part of keyframe ``name`` (its mapping's ``keys``), None when it
    has none or all of it is 0. The centre of ``rotate`` and ``shear`` is ``center`` when
    given, otherwise, per axis, the fixed point of the keyframe's own flow (x_U, y_V) when it
    has one, else the reference image's centre ((W − 1)/2, (H − 1)/2)."""
    given = [k for k in AFFINE_KEYS if k in keys]
    if not given:
        return None
    if "camera" in keys:
        raise doc.error(
            keys[given[0]][0],
            f"{name}.{given[0]}",
            "a keyframe gives camera: or flows (x, y, rotate, shear, u2, v1), not both",
        )
    values: dict[str, float] = {}
    for key in ("u2", "v1"):
        if key in keys:
            values[key] = _bounded(doc, keys[key][1], f"{name}.{key}", MAX_CROSS, "")
    if "rotate" in keys:
        from ..engine.affine import MAX_ROTATION  # late: engine.affine loads NumPy

        values["rotate"] = _bounded(
            doc,
            keys["rotate"][1],
            f"{name}.rotate",
            MAX_ROTATION,
            "° per frame, counter-clockwise (y up); the three-shear decomposition of the "
            "Green's filter takes at most a quarter turn per frame",
        )
    if "shear" in keys:
        values["shear"] = _bounded(
            doc,
            keys["shear"][1],
            f"{name}.shear",
            MAX_SHEAR,
            "° per frame, the lean of the verticals",
        )
    center = None
    if "center" in keys:
        if "rotate" not in keys and "shear" not in keys:
            raise doc.error(
                keys["center"][0],
                f"{name}.center",
                "is the centre of rotate and shear: give one of them with it",
            )
        center = _point(doc, keys["center"][1], f"{name}.center")
    affine = Affine(
        values.get("u2", 0.0),
        values.get("v1", 0.0),
        values.get("rotate", 0.0),
        values.get("shear", 0.0),
    )
    if affine.is_zero:
        return None
    if affine.rotate != 0.0 or affine.shear != 0.0:
        if center is None:
            w, h = reference_size
            center = (
                _fixed_or(x, (w - 1) / 2.0),
                _fixed_or(y, (h - 1) / 2.0),
            )
        affine = Affine(affine.u2, affine.v1, affine.rotate, affine.shear, center)
    A, _ = compose_affine(x, y, affine)
    problem = affine_problem(A)
    if problem is not None:
        first = next(k for k in ("rotate", "shear", "u2", "v1") if k in keys)
        raise doc.error(
            keys[first][1],
            f"{name}.{first}",
            f"the keyframe's whole motion (x, y, rotate, shear, u2, v1 together): {problem}",
        )
    return affine


def _fixed_or(flow: Flow1D | None, default: float) -> float:
    fixed = flow.fixed_point if flow is not None else None
    return default if fixed is None else fixed + 0.0


def _bounded(doc: _Doc, node: Node, field: str, bound: float, unit: str) -> float:
    value = _number(doc, node, field)
    if not abs(value) <= bound:
        raise doc.error(
            node, field, f"{value:g} is outside -{bound:g} to {bound:g}{unit and ' (' + unit + ')'}"
        )
    return value + 0.0


def _point(doc: _Doc, node: Node, field: str) -> tuple[float, float]:
    if not (isinstance(node, SequenceNode) and len(node.value) == 2):
        raise doc.error(
            node,
            field,
            f"must be [x, y], two numbers (the paper's frame, y up), got {_describe(node)}",
        )
    point = tuple(_number(doc, n, f"{field}[{i}]") for i, n in enumerate(node.value))
    for i, (n, value) in enumerate(zip(node.value, point)):
        if not abs(value) <= MAX_OFFSET:
            raise doc.error(
                n, f"{field}[{i}]", f"{value:g} is beyond any image (allowed: |x| <= 1e+09)"
            )
    return point[0] + 0.0, point[1] + 0.0


def check_tweens(
    doc: _Doc,
    node: SequenceNode,
    field: str,
    keyframes: tuple[Keyframe, ...],
    tween_nodes: list[Node | None],
) -> None:
    """Refuse an in-between frame the decomposition cannot take. Between two valid keyframes
    that only rotate (and zoom or stretch along x and y) every in-between is valid: the angle
    and u1, v2 stay between their ends. A shear or a cross term can bend the map through a
    singular or too-oblique one, so those tweens are checked frame by frame."""
    count = len(keyframes)
    for k, key in enumerate(keyframes):
        if not key.tween:
            continue
        nxt = keyframes[(k + 1) % count]
        if not any(a is not None and (a.u2 or a.v1 or a.shear) for a in (key.affine, nxt.affine)):
            continue
        ease = EASES[nxt.ease]
        for j in range(1, key.tween + 1):
            t = ease(j / (key.tween + 1))
            affine = _tween_affine(key.affine, nxt.affine, t)
            if affine is None or affine.is_zero:
                continue
            x, y = _tween_flow(key.x, nxt.x, t), _tween_flow(key.y, nxt.y, t)
            problem = affine_problem(compose_affine(x, y, affine)[0])
            if problem is not None:
                where = tween_nodes[k] if tween_nodes[k] is not None else node.value[k]
                raise doc.error(
                    where,
                    f"{field}[{k}].tween",
                    f"in-between {j} of {key.tween} (t = {t:.4g}) towards "
                    f"{field}[{(k + 1) % count}]: {problem} (the tween of a shear or of u2, v1 "
                    "passes through a map the decomposition refuses; add a keyframe between)",
                )


def check_method(doc: _Doc, top: dict, method: str, layers, camera: dict) -> None:
    """A preset whose own ``method`` cannot render its rotation or shear is refused at its
    ``method`` (``--method`` is checked when the render starts). The camera-move renderer
    (``blur: shutter``, ``output_size``) follows a rotation or shear as a camera's turn
    (``motionfx.rendering.camera.frame_maps``)."""
    if not uses_affine(layers):
        return
    if method in AFFINE_METHODS:
        return
    for layer in layers:
        for key in layer.keyframes:
            if key.affine is not None:
                raise doc.error(
                    top["method"][1],
                    "method",
                    f"{method} renders separable flows (x, y) only, and the keyframe at line "
                    f"{key.line} rotates or shears (rotate, shear, u2, v1); allowed with "
                    f"them: {', '.join(AFFINE_METHODS)}",
                )


def uses_affine(layers) -> bool:
    """Whether any keyframe of ``layers`` rotates, shears or has u2 or v1."""
    return any(key.affine is not None for layer in layers for key in layer.keyframes)


__all__ = [
    "AFFINE_KEYS",
    "AFFINE_METHODS",
    "MAX_CROSS",
    "MAX_SHEAR",
    "check_method",
    "check_tweens",
    "parse_affine",
    "uses_affine",
]
