"""Make docs/images/rerun-reach.png: the web viewer at one moment of a simulated run.

The moment: ``workcells/quality-control-sim.yaml`` (the PyBullet UR10 and the simulated
operator, learning online from an empty library), 89.0 s in: the operator reaches from
N towards QC2_in while the robot heads into that slot; the predictor named QC2_in at
88.78 s and the robot stood still at 88.92 s, 0.2 s before the hand arrived.

How: run the workcell with a ``rerun`` output; keep the session up to that moment (the
viewer opens a file at its last instant); serve it with the bundled web viewer
(``python -m rerun --web-viewer``) and the output's default layout; take the
screenshot in headless Chromium through playwright-core (``npm install
playwright-core`` in ``--node-modules``; Debian's ``chromium``, software WebGL); add a
caption band naming what is in the picture.

    .venv/bin/python plugins/rerun/tools/rerun_picture.py --node-modules /tmp/shot
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]
AT_S = 89.0
WEB_PORT, GRPC_PORT = 9099, 9899
CAPTION = [
    "reachflow view: workcells/quality-control-sim.yaml at t = 89.00 s (Rerun web viewer, "
    "the rerun output's default layout)",
    "The hand (orange ball; its last 2 s fade behind it) has left N for QC2_in. The predictor "
    "named QC2_in at 88.78 s (yellow: the predicted area,",
    "its score on the right), so the robot, heading into qc2_in, was paused (dark red marker "
    "above QC2_in, and the robot log) 0.2 s before the hand arrived."
]
SHOT_JS = """
const { chromium } = require('playwright-core');
(async () => {
  const [url, out] = process.argv.slice(2);
  const browser = await chromium.launch({ executablePath: '/usr/bin/chromium',
    args: ['--no-sandbox', '--use-angle=swiftshader', '--enable-unsafe-swiftshader'] });
  const page = await browser.newPage({ viewport: { width: 1400, height: 820 } });
  await page.goto(url);
  // The viewer follows the stream to its last instant; software WebGL takes its time.
  await page.waitForTimeout(60000);
  await page.screenshot({ path: out });
  await browser.close();
})();
"""


def run_session(folder: Path) -> Path:
    from reachflow.host import load_host
    from reachflow.run import Run
    from reachflow.workcell import load_workcell

    text = (ROOT / "workcells" / "quality-control-sim.yaml").read_text()
    head, _, _ = text.partition("\noutputs:")
    library = next(line for line in head.splitlines() if "library:" in line)
    head = head.replace(library, "  library: motions.npz")
    path = folder / "qc.yaml"
    path.write_text(head + "\noutputs:\n  - {type: rerun, save: qc.rrd}\n")
    host = load_host()
    Run(load_workcell(path, host), host).execute()
    return folder / "qc.rrd"


def trimmed(session: Path, at_s: float, out: Path) -> Path:
    """The session up to ``at_s``: rows after it dropped, static rows kept."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import rerun as rr

    def cut(chunk: rr.chunk.Chunk) -> list[rr.chunk.Chunk]:
        batch = chunk.to_record_batch()
        if "t" not in batch.schema.names:
            return [chunk]
        keep = pc.less_equal(batch.column("t").cast(pa.int64()), int(at_s * 1e9))
        return rr.chunk.Chunk.from_record_batch(batch.filter(keep))

    rr.chunk.RrdReader(session).stream().flat_map(cut).write_rrd(
        out, application_id="reachflow", recording_id="rerun-picture"
    )
    return out


def layout(folder: Path) -> Path:
    import rerun.blueprint as rrb
    from reachflow_rerun.layout import default_blueprint

    from reachflow.host import load_host
    from reachflow.workcell import load_workcell

    workcell = load_workcell(folder / "qc.yaml", load_host())
    path = folder / "layout.rbl"
    default_blueprint(rrb, workcell.areas).save("reachflow", path)
    return path


def screenshot(files: list[Path], node_modules: Path, out: Path) -> None:
    server = subprocess.Popen(
        [sys.executable, "-m", "rerun", "--web-viewer", "--web-viewer-port", str(WEB_PORT),
         "--port", str(GRPC_PORT), *map(str, files)],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True,  # `python -m rerun` runs the viewer as a child: end both
    )
    try:
        time.sleep(3)
        script = node_modules / "rerun_shot.js"
        script.write_text(SHOT_JS)
        url = (f"http://127.0.0.1:{WEB_PORT}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A"
               f"{GRPC_PORT}%2Fproxy&renderer=webgl")
        subprocess.run(["node", str(script), url, str(out)], cwd=node_modules, check=True,
                       timeout=180)
    finally:
        os.killpg(server.pid, signal.SIGTERM)
        server.wait(10)


def caption(shot: Path, out: Path) -> None:
    from PIL import Image, ImageDraw, ImageFont

    image = Image.open(shot).convert("RGB")
    try:
        font = ImageFont.truetype("DejaVuSans.ttf", 16)
    except OSError:
        font = ImageFont.load_default()
    band = 14 + 24 * len(CAPTION)
    framed = Image.new("RGB", (image.width, image.height + band), (250, 250, 250))
    framed.paste(image, (0, 0))
    draw = ImageDraw.Draw(framed)
    for i, line in enumerate(CAPTION):
        draw.text((12, image.height + 8 + 24 * i), line, fill=(20, 20, 20), font=font)
    small = framed.resize((framed.width * 4 // 5, framed.height * 4 // 5), Image.LANCZOS)
    small.quantize(colors=128, method=Image.Quantize.MEDIANCUT).save(out, optimize=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--node-modules", type=Path, required=True,
                        help="a folder where `npm install playwright-core` was run")
    parser.add_argument("--out", type=Path, default=ROOT / "docs" / "images" / "rerun-reach.png")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        session = run_session(folder)
        files = [trimmed(session, AT_S, folder / "moment.rrd"), layout(folder)]
        shot = folder / "shot.png"
        screenshot(files, args.node_modules.resolve(), shot)
        caption(shot, args.out)
    print(f"wrote {args.out} ({args.out.stat().st_size / 1024:.0f} KiB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
