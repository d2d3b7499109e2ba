"""Regenerate every picture of the gallery and of the README, and the gallery page ``docs/gallery/index.md``.

Run from the repository root::

    python docs/gallery/make.py                    # everything (a few minutes: the suite runs 32 scenarios)
    python docs/gallery/make.py --only snapshot    # some pictures, by name (comma-separated)
    python docs/gallery/make.py --quick --out DIR  # short runs and coarse figures, written to DIR

Each picture is one ``rmp`` command (run with this interpreter, on this checkout), the same one the gallery
page shows. Every PNG is then kept small: at most :data:`MAX_WIDTH_PX` wide and :data:`MAX_BYTES` big
(:func:`shrink`).
"""

from __future__ import annotations

import argparse
import io
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MAX_WIDTH_PX = 1000
MAX_BYTES = 300_000
UR5_HOME = ["0.6", "-1.2", "1.3", "-1.7", "-1.5708", "0"]


@dataclass(frozen=True)
class Picture:
    """One picture: its name, file (from the repository root), what it shows, and its ``rmp`` arguments.

    ``{out}`` in the arguments is the output file, ``{share}`` the folder that holds example-robot-data;
    ``quick`` are extra arguments for ``--quick`` (shorter runs, coarser figures).
    """

    name: str
    file: str
    caption: str
    args: list[str]
    quick: list[str] = field(default_factory=list)


FIGURE_QUICK = ["--resolution", "6", "--seeds", "1"]
PICTURES = [
    Picture(
        "snapshot",
        "docs/snapshot.png",
        "The Panda reaches around a pillar to the green target: its tool's path in purple, two earlier "
        "poses ghosted in blue (the README picture).",
        ["run", "box_reach", "--ghosts", "2", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "shelf_mesh_reach",
        "docs/shelf_mesh_reach.png",
        "Reaching into a shelf given as an STL mesh (non-convex; MuJoCo collides it piece by piece).",
        ["run", "shelf_mesh_reach", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "box_reach_camera",
        "docs/box_reach_camera.png",
        "box_reach with the pillar seen only by a simulated depth camera: the blue dots are its last cloud, "
        "all the controller knew of the pillar.",
        ["run", "box_reach_camera", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "escape",
        "docs/escape.png",
        "A trap: the target sits right behind a wall, where deterministic RMPs stall; the Wasserstein "
        "resolver commits to one way around it.",
        ["run", "trap_behind_wall", "--resolver", "wasserstein", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "trap_escape",
        "docs/gallery/trap_escape.png",
        "A generated trap (asymmetric: the side wall closes one way): the Panda's tool and body proposals, "
        "resolved by the Wasserstein barycenter, take it around the open end; the deterministic resolver "
        "stalls in front of the wall.",
        ["run", "docs/gallery/trap-panda-4242-1.toml", "--ghosts", "3", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "posture_escape",
        "docs/gallery/posture_escape.png",
        "A generated trap where the tool's and the body's ways around the wall stall: the posture proposal "
        "takes the Panda over the wall's top to a collision-free IK posture whose hand reaches the target.",
        ["run", "docs/gallery/trap-panda-4242-7.toml", "--ghosts", "3", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "shelf_settle",
        "docs/gallery/shelf_settle.png",
        "A generated shelf whose target leaves the xArm7's hand less room than the collision barrier's "
        "standoff: the posture proposal settles on a collision-free posture along a checked joint path and "
        "puts the hand on the target; without settling it stops 1.5 cm short.",
        ["run", "docs/gallery/clutter-xarm7-4242-4.toml", "--ghosts", "3", "--snapshot", "{out}"],
        ["--duration", "0.6"],
    ),
    Picture(
        "robot_spheres",
        "docs/robot_spheres.png",
        "The UR5, loaded by its URDF path, with its fitted control spheres.",
        [
            "robot",
            "spheres",
            "{share}/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf",
            "--ee-frame",
            "tool0",
            "--package-dir",
            "{share}",
            "--home",
            *UR5_HOME,
            "--snapshot",
            "{out}",
        ],  # fmt: skip
    ),
    Picture(
        "spheres_xarm7",
        "docs/gallery/spheres_xarm7.png",
        "The xArm7 at home with its control spheres (registered arm).",
        ["robot", "spheres", "xarm7", "--snapshot", "{out}"],
    ),
    Picture(
        "suite_traps",
        "docs/gallery/suite_traps.png",
        "Every method on four seeded trap scenarios: success, clearance and time to target per method.",
        ["bench", "suite", "traps", "--n", "4", "--compare", "--workers", "2", "--plot", "{out}"],
        ["--n", "1"],
    ),
    Picture(
        "figure_attractor_3state",
        "docs/gallery/figure_attractor_3state.png",
        "Paper figure: the three-state example, discount gamma against beta (stuck black, reached white).",
        ["figure", "attractor-3state", "--out", "{out}"],
        FIGURE_QUICK,
    ),
    Picture(
        "figure_attractor_pacboy",
        "docs/gallery/figure_attractor_pacboy.png",
        "Paper figure: the PacBoy grid, discount gamma against beta (stuck black, reached white).",
        ["figure", "attractor-pacboy", "--out", "{out}"],
        FIGURE_QUICK,
    ),
    Picture(
        "figure_tyranny",
        "docs/gallery/figure_tyranny.png",
        "Paper figure: the tyranny of the majority, beta against the number of goal objectives.",
        ["figure", "tyranny", "--out", "{out}"],
        FIGURE_QUICK,
    ),
    Picture(
        "figure_mmd",
        "docs/gallery/figure_mmd.png",
        "Paper figure: mean-estimation error of MMD herding, the sum-of-experts KDE and an iid mixture.",
        ["figure", "mmd", "--out", "{out}"],
        FIGURE_QUICK,
    ),
]


def share_folder() -> str:
    """The folder that holds ``example-robot-data`` (``package://`` meshes resolve from there)."""
    import robots

    return str(robots.load("ur5").package_dir)


def shown_command(picture: Picture) -> str:
    """The command as the gallery page shows it (``SHARE`` for the example-robot-data folder)."""
    words = [word.format(out=picture.file, share="SHARE") for word in picture.args]
    return "rmp " + " ".join(words)


def shrink(path: Path) -> tuple[int, int, int]:
    """Keep ``path`` at most :data:`MAX_WIDTH_PX` wide and :data:`MAX_BYTES` big; return width, height, bytes.

    A wider picture is resized; one still too big is stored with a 256-colour palette, and halved in size
    until it fits.
    """
    from PIL import Image

    image = Image.open(path)
    image.load()
    width = min(image.width, MAX_WIDTH_PX)
    palette = False
    while True:
        height = round(image.height * width / image.width)
        shown = image if width == image.width else image.convert("RGB").resize((width, height), Image.LANCZOS)
        if palette:
            shown = shown.convert("RGB").quantize(256)
        buffer = io.BytesIO()
        shown.save(buffer, format="PNG", optimize=True)
        if buffer.tell() <= MAX_BYTES:
            break
        if palette:
            width //= 2
        palette = True
    path.write_bytes(buffer.getvalue())
    return shown.width, shown.height, buffer.tell()


def make(picture: Picture, out: Path, quick: bool, share: str) -> None:
    """Run the picture's command, writing ``out``; raise ``RuntimeError`` if it writes nothing."""
    new = out.with_name(f".{out.stem}.new.png")  # the old picture stays until the new one is made
    args = [word.format(out=str(new), share=share) for word in picture.args]
    if quick:
        args += picture.quick
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    out.parent.mkdir(parents=True, exist_ok=True)
    new.unlink(missing_ok=True)
    start = time.monotonic()
    done = subprocess.run(
        [sys.executable, "-m", "scenarios", *args], cwd=ROOT, env=env, capture_output=True, text=True
    )
    if not new.is_file():
        tail = "\n".join((done.stderr or done.stdout).strip().splitlines()[-5:])
        raise RuntimeError(f"{picture.name}: {shown_command(picture)} wrote no picture:\n{tail}")
    width, height, size = shrink(new)
    os.replace(new, out)
    print(f"{picture.name}: {out} ({width}x{height} px, {size // 1000} kB, {time.monotonic() - start:.0f} s)")


def index_page(pictures: list[Picture], page: Path, files: dict[str, Path]) -> str:
    """The gallery page: each picture, one line on what it shows, and the command that makes it."""
    lines = [
        "# Gallery",
        "",
        "Every picture here is made by one command; `python docs/gallery/make.py` (from the repository root)",
        'runs them all again. `SHARE` is the folder that holds `example-robot-data` (`robots.load("ur5")'
        ".package_dir`).",
        "",
    ]
    for picture in pictures:
        link = os.path.relpath(files[picture.name], page.parent).replace(os.sep, "/")
        lines += [
            f"## {picture.name.replace('_', ' ')}",
            "",
            f"![{picture.caption}]({link})",
            "",
            picture.caption,
            "",
            f"```\n{shown_command(picture)}\n```",
            "",
        ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    """Make the pictures (all, or ``--only``), then the gallery page; 0 when every picture was written."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--only", metavar="NAMES", help=f"comma-separated: {', '.join(p.name for p in PICTURES)}"
    )
    parser.add_argument("--out", metavar="DIR", help="write the pictures and index.md to DIR instead")
    parser.add_argument("--quick", action="store_true", help="short runs and coarse figures (for tests)")
    args = parser.parse_args(argv)
    names = {p.name for p in PICTURES}
    wanted = names if args.only is None else set(args.only.split(","))
    if wanted - names:
        parser.error(
            f"unknown pictures {', '.join(sorted(wanted - names))}; valid: {', '.join(sorted(names))}"
        )
    chosen = [p for p in PICTURES if p.name in wanted]
    out_dir = Path(args.out).resolve() if args.out else None
    files = {p.name: (out_dir / Path(p.file).name if out_dir else ROOT / p.file) for p in PICTURES}
    share, failed = share_folder(), []
    for picture in chosen:
        try:
            make(picture, files[picture.name], args.quick, share)
        except RuntimeError as error:
            print(error, file=sys.stderr)
            failed.append(picture.name)
    page = (out_dir or ROOT / "docs" / "gallery") / "index.md"
    listed = chosen if out_dir else PICTURES
    page.write_text(index_page(listed, page, files) + "\n", encoding="utf-8")
    print(f"wrote {page}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
