"""The architecture picture for the README: the render pipeline and the package floors.

python experiments/draw_architecture.py [--out figures/architecture.png]

Draws prescription -> lens -> rays -> trace -> raster -> FrFT -> image, with the scene that
composes the render around it, the packages that feed the trace below it (glass, surfaces,
solvers, grinder), io (files in and out) and the CLI above. Matplotlib only; no numbers are
computed. Before saving, every text is checked to lie inside its box and to overlap no
other text, so an edit that makes the picture unreadable fails here.
"""

from __future__ import annotations

import argparse
import pathlib

import matplotlib.pyplot as plt
from matplotlib.patches import FancyArrowPatch, FancyBboxPatch

ROOT = pathlib.Path(__file__).resolve().parent.parent
WIDTH, HEIGHT, DPI = 18.0, 10.0, 110  # inches; 1980 x 1100 pixels

# (face, edge) per kind of box
STYLES = {
    "numerics": ("#dbe9f6", "#2b6ca3"),
    "file": ("#f0f0f0", "#6e6e6e"),
    "scene": ("#eef7ea", "#3c8d2f"),
    "io": ("#fdebd3", "#c27a0e"),
    "cli": ("#ece3f3", "#6b3fa0"),
}

# the pipeline row: (title, package, lines)
PIPELINE = [
    (
        "prescription",
        "file read by io",
        ["YAML / Zemax (.zmx)", "surfaces, glasses,", "thicknesses"],
    ),
    ("lens", "jaxbokeh.lens", ["LensSystem pytree", "paraxial data", "(EFL, BFL, f-number)"]),
    ("rays", "jaxbokeh.render", ["entrance grid", "point light,", "aperture mask"]),
    (
        "trace",
        "jaxbokeh.trace",
        ["spheres: closed form", "aspheres: false position", "status per ray"],
    ),
    ("raster", "jaxbokeh.render", ["sensor triangles", "flux-conserving", "splat"]),
    ("FrFT", "jaxbokeh.fourier", ["ringing: fractional", "Fourier transform", "of the aperture"]),
    ("image", "file written by io", ["EXR (linear) / PNG", "H x W (x C)", "+ JSON of the run"]),
]
# the row below, under lens .. raster: (title, lines, [(target, where on its lower edge, 0..1)])
FEEDS = [
    (
        "jaxbokeh.glass",
        ["Sellmeier, Schott, nd/Vd", "indices n(wavelength)"],
        [("lens", 0.5), ("trace", 0.12)],
    ),
    ("jaxbokeh.surfaces", ["plane, sphere, asphere:", "sag and normals"], [("trace", 0.3)]),
    ("jaxbokeh.solvers", ["false position, Illinois,", "bisection; proxies"], [("trace", 0.5)]),
    ("jaxbokeh.grinder", ["ring height maps, dust", "-> normal maps"], [("trace", 0.85)]),
]
FLOORS = "_arrays < glass < surfaces < solvers < lens < trace < grinder < render < fourier"


def _box(ax, x, y, w, h, kind, texts, boxes):
    """A rounded box at (x, y) (lower left, inches) with `texts`: (dy from top, text, kw)."""
    face, edge = STYLES[kind]
    patch = FancyBboxPatch(
        (x, y), w, h, boxstyle="round,pad=0,rounding_size=0.12", fc=face, ec=edge, lw=1.6
    )
    ax.add_patch(patch)
    artists = [
        ax.text(x + w / 2, y + h - dy, s, ha="center", va="top", **kw) for dy, s, kw in texts
    ]
    boxes.append((patch, artists))
    return (x, y, w, h)


def _arrow(ax, start, end, color="#333333", style="-|>", **kw):
    ax.add_patch(
        FancyArrowPatch(
            start, end, arrowstyle=style, mutation_scale=18, lw=1.6, color=color,
            shrinkA=0, shrinkB=0, **kw,
        )
    )  # fmt: skip


TITLE = {"fontsize": 14, "fontweight": "bold"}
PKG = {"fontsize": 10, "family": "monospace", "color": "#444444"}
BODY = {"fontsize": 11}


def draw() -> tuple[plt.Figure, list]:
    fig = plt.figure(figsize=(WIDTH, HEIGHT), dpi=DPI)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, WIDTH)
    ax.set_ylim(0, HEIGHT)
    ax.set_axis_off()
    boxes: list = []

    w, gap, y, h = 2.1, 0.4, 4.1, 1.75
    x0 = (WIDTH - (len(PIPELINE) * w + (len(PIPELINE) - 1) * gap)) / 2
    at = {}
    for i, (title, pkg, lines) in enumerate(PIPELINE):
        x = x0 + i * (w + gap)
        texts = [(0.12, title, TITLE), (0.42, pkg, PKG)]
        texts += [(0.72 + 0.3 * k, s, BODY) for k, s in enumerate(lines)]
        kind = "file" if pkg.startswith("file") else "numerics"
        at[title] = _box(ax, x, y, w, h, kind, texts, boxes)
    for a, b in zip(PIPELINE, PIPELINE[1:], strict=False):
        (xa, ya, wa, ha), (xb, _, _, _) = at[a[0]], at[b[0]]
        _arrow(ax, (xa + wa, ya + ha / 2), (xb, ya + ha / 2))

    # the row that feeds the pipeline, under lens .. raster
    fy, fh = 1.45, 1.15
    under = ("lens", "rays", "trace", "raster")
    for (title, lines, targets), over in zip(FEEDS, under, strict=True):
        x = at[over][0]
        texts = [(0.12, title, {**PKG, "fontsize": 11, "fontweight": "bold", "color": "black"})]
        texts += [(0.45 + 0.3 * k, s, BODY) for k, s in enumerate(lines)]
        _box(ax, x, fy, w, fh, "numerics", texts, boxes)
        for k, (target, land) in enumerate(targets):  # side by side on the target's lower edge
            start = (x + w / 2 + 0.45 * k, fy + fh)
            _arrow(ax, start, (at[target][0] + land * w, y), color=STYLES["numerics"][1])

    # the scene: a frame around what it composes
    sx0, sx1 = at["lens"][0] - 0.25, at["FrFT"][0] + w + 0.25
    sy0, sy1 = fy - 0.3, y + h + 1.2
    scene_texts = [
        (0.12, "jaxbokeh.scene", {**PKG, "fontsize": 13, "fontweight": "bold", "color": "black"}),
        (
            0.45,
            "Scene (lens, light, aperture, grinder, FrFT, sensor, focus): one pytree, no files",
            BODY,
        ),
        (
            0.75,
            "render_scene(scene) -> (image, info): pure, differentiable;"
            " every number by path (scene.parameters())",
            BODY,
        ),
    ]
    _box(ax, sx0, sy0, sx1 - sx0, sy1 - sy0, "scene", scene_texts, boxes)
    ax.patches[-1].set_zorder(0)  # a frame behind the boxes it holds

    # io: files in and out
    iy, ih = 7.55, 0.95
    io_texts = [
        (0.12, "jaxbokeh.io  -  reads and writes formats only", {**TITLE, "fontsize": 13}),
        (
            0.5,
            "reads prescriptions, Zemax files, render configs, aperture and dust images"
            " -> LensSystem / Scene;   writes EXR, PNG and JSON",
            BODY,
        ),
    ]
    _box(ax, 0.4, iy, WIDTH - 0.8, ih, "io", io_texts, boxes)
    px, py, pw, ph = at["prescription"]
    _arrow(ax, (px + pw / 2, py + ph), (px + pw / 2, iy), color=STYLES["io"][1])
    qx, qy, qw, qh = at["image"]
    _arrow(ax, (qx + qw / 2, iy), (qx + qw / 2, qy + qh), color=STYLES["io"][1])
    down, up = WIDTH / 2 - 2.2, WIDTH / 2 + 2.2
    _arrow(ax, (down, iy), (down, sy1), color=STYLES["io"][1])
    _arrow(ax, (up, sy1), (up, iy), color=STYLES["io"][1])
    label = {"fontsize": 11, "ha": "left", "va": "center", "color": STYLES["io"][1]}
    mid = (iy + sy1) / 2
    boxes.append((None, [ax.text(down + 0.12, mid, "load_scene(path) -> Scene", **label)]))
    boxes.append((None, [ax.text(up + 0.12, mid, "write_render(scene, image, info)", **label)]))

    # the CLI on top
    cw, cy, ch = 9.6, 8.95, 0.8
    cli_texts = [
        (0.1, "cli  (jaxbokeh render | trace | info | convert | glass | draw)", TITLE),
        (0.45, "composes io + scene: load_scene -> render_scene -> write_render", BODY),
    ]
    _box(ax, (WIDTH - cw) / 2, cy, cw, ch, "cli", cli_texts, boxes)
    _arrow(ax, (WIDTH / 2, cy), (WIDTH / 2, iy + ih), color=STYLES["cli"][1])

    foot = (
        "Arrows: data.  A package imports only from floors below its own:  "
        f"{FLOORS} < scene < io < cli   (each package's docstring: 'May import:')"
    )
    boxes.append((None, [ax.text(WIDTH / 2, 0.55, foot, ha="center", va="center", fontsize=11)]))
    return fig, boxes


def check_layout(fig, boxes) -> list[str]:
    """Problems: a text outside its box, or two texts that overlap (display coordinates)."""
    renderer = fig.canvas.get_renderer()
    problems, placed = [], []
    for patch, texts in boxes:
        frame = patch.get_window_extent(renderer) if patch is not None else None
        for t in texts:
            bb = t.get_window_extent(renderer).expanded(1.02, 1.05)
            if frame is not None and not (
                frame.x0 <= bb.x0 and bb.x1 <= frame.x1 and frame.y0 <= bb.y0 and bb.y1 <= frame.y1
            ):
                problems.append(f"{t.get_text()!r} leaves its box")
            problems += [f"{t.get_text()!r} overlaps {o.get_text()!r}" for o, ob in placed
                         if bb.overlaps(ob)]  # fmt: skip
            placed.append((t, bb))
    return problems


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", type=pathlib.Path, default=ROOT / "figures" / "architecture.png")
    args = ap.parse_args(argv)
    fig, boxes = draw()
    fig.canvas.draw()
    problems = check_layout(fig, boxes)
    if problems:
        raise SystemExit("layout problems:\n" + "\n".join(problems))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=DPI, facecolor="white")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
