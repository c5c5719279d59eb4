"""``cuelearn render``: draw a table layout to a PNG.

    cuelearn render [--layout rack|random|FILE] [--seed S] [--table T] [--width PX] --out table.png

``--layout`` is ``rack`` (default), ``random`` (seeded by ``--seed``; without
one, the seed drawn is printed on stderr) or a layout JSON file (format in
docs/game.md; its ``table`` is used unless ``--table`` is given). ``--width``
is the picture's width in pixels (height is half of it; at most 4096, a few
seconds' work); the picture marks the directions of phi = 0 and 90 degrees
(docs/physics.md, "Frame and angles"). ``--paper`` draws the networks' exact
256 x 128 view instead (no antialiasing, no marks, ``--width`` ignored).
"""

from __future__ import annotations

import argparse
import sys

from cuelearn.cli.arguments import SEED_MAX, seed

MIN_WIDTH, MAX_WIDTH = 16, 4096


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--layout", default="rack", help="rack (default), random, or a layout JSON file")
    parser.add_argument("--seed", type=seed, default=None, help=f"seed of a random layout, 0 to {SEED_MAX:,}")
    parser.add_argument("--table", default=None, help="table preset (default: the layout file's, else pool-7ft)")
    parser.add_argument("--width", type=int, default=1024,
                        help=f"picture width in pixels, {MIN_WIDTH} to {MAX_WIDTH} (default 1024)")
    parser.add_argument("--paper", action="store_true", help="the paper's exact 256x128 view, not antialiased")
    parser.add_argument("--out", required=True, help="output PNG path")


def resolve_layout(args):
    """(table name, Layout) from --layout/--seed/--table; UserError on bad input."""
    from cuelearn.cli.main import UserError
    from cuelearn.game import LayoutError, load_layout, rack_layout, random_layout
    from cuelearn.physics import TABLE_NAMES

    table = args.table
    if table is not None and table not in TABLE_NAMES:
        raise UserError(f"unknown table {table!r}; known tables: {', '.join(TABLE_NAMES)}")
    try:
        if args.layout == "rack":
            table = table or "pool-7ft"
            return table, rack_layout(table)
        if args.layout == "random":
            table = table or "pool-7ft"
            seed_ = args.seed
            if seed_ is None:
                import secrets

                seed_ = secrets.randbelow(SEED_MAX + 1)
                command = getattr(args, "command", "render")
                print(f"cuelearn {command}: random layout seed {seed_} (--seed {seed_} draws it again)",
                      file=sys.stderr)
            return table, random_layout(seed_, table)
        layout = load_layout(args.layout)
    except LayoutError as exc:
        raise UserError(str(exc)) from None
    if table is not None and table != layout.table:
        raise UserError(f"layout file {args.layout!r} is for table {layout.table}, not {table}")
    return layout.table, layout


def run(args) -> int:
    from pathlib import Path

    from cuelearn.cli.main import UserError
    from cuelearn.render import TopView

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise UserError(f"--out must name a .png file, got {args.out!r}")
    if not out.parent.exists():
        raise UserError(f"output folder {str(out.parent)!r} does not exist")
    if not args.paper and not MIN_WIDTH <= args.width <= MAX_WIDTH:
        raise UserError(f"--width must be between {MIN_WIDTH} and {MAX_WIDTH} pixels, got {args.width}")
    table, layout = resolve_layout(args)
    view = TopView(table, 256, 128) if args.paper else TopView(table, args.width, antialias=True)
    try:
        view.save_png(layout.to_state(), out, compass=not args.paper)
    except OSError as exc:
        raise UserError(f"cannot write {args.out!r}: {exc.strerror or exc}") from None
    print(f"wrote {out} ({view.width}x{view.height}, {table}, {len(layout.reds)} reds)")
    return 0
