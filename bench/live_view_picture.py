"""A picture of the live view (docs/img/live-view.png), drawn with matplotlib from the messages a running
`hub serve --foxglove PORT` sends to a WebSocket client: not a screenshot of Foxglove (its app is not on this machine).

Run from the repository root while a show runs with `--foxglove 8765`:
    .venv/bin/python bench/live_view_picture.py ws://127.0.0.1:8765 --seconds 40 -o docs/img/live-view.png
It subscribes to every scene channel and /metrics, keeps the latest scene and the whole HD series, and draws what a
3D panel (targets, tree links, FLSs coloured by state, then by swarm) and a Plot panel on /metrics.hd_mm would show.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator import foxglove_live as fl  # noqa: E402
from orchestrator.foxglove_client import LiveViewClient  # noqa: E402
from orchestrator.foxglove_scene import STATE_COLORS, decode_points  # noqa: E402
from swarical.figures import pyplot, save_png  # noqa: E402

SCENE = [fl.TOPIC_TARGETS, fl.TOPIC_FLS_TREE, fl.TOPIC_SWARM_TREE, fl.TOPIC_FLS_STATE, fl.TOPIC_FLS_SWARM,
         fl.TOPIC_METRICS]


def capture(url: str, seconds: float) -> tuple[dict, list[tuple[float, float]]]:
    """The latest message of each scene channel and the (t_s, hd_mm) series, over `seconds`."""
    latest: dict = {}
    hd: list[tuple[float, float]] = []
    with LiveViewClient(url) as client:
        client.wait_for_channels(len(SCENE) + 1, 20)
        client.subscribe(SCENE)
        for topic, _log_ns, message in client.messages(seconds):
            if topic == fl.TOPIC_METRICS:
                if message["hd_mm"] is not None:
                    hd.append((message["t_s"], message["hd_mm"]))
            else:
                latest[topic] = message
    return latest, hd


def draw(latest: dict, hd: list[tuple[float, float]], output: Path) -> Path:
    plt = pyplot()
    fig = plt.figure(figsize=(13, 5.2))
    spheres = latest[fl.TOPIC_TARGETS].entities[0].spheres
    targets = np.array([[s.pose.position.x, s.pose.position.y, s.pose.position.z] for s in spheres])
    for panel, topic, title in ((1, fl.TOPIC_FLS_STATE, "/fls/state (colour = state)"),
                                (2, fl.TOPIC_FLS_SWARM, "/fls/swarm (colour = swarm)")):
        ax = fig.add_subplot(1, 3, panel, projection="3d")
        for links, colour in ((fl.TOPIC_FLS_TREE, "0.6"), (fl.TOPIC_SWARM_TREE, "red")):
            points = latest[links].entities[0].lines[0].points
            segments = np.array([[p.x, p.y, p.z] for p in points]).reshape(-1, 2, 3)
            for a, b in segments:
                ax.plot(*np.stack([a, b]).T, color=colour, linewidth=0.6)
        ax.scatter(*targets.T, s=14, facecolors="none", edgecolors="black", linewidths=0.4, depthshade=False)
        cloud = decode_points(latest[topic].data)
        rgba = np.stack([cloud["red"], cloud["green"], cloud["blue"], cloud["alpha"]], axis=1) / 255
        ax.scatter(cloud["x"], cloud["y"], cloud["z"], s=6, c=rgba, depthshade=False)
        ax.set_title(title, fontsize=10)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    ax = fig.add_subplot(1, 3, 3)
    if hd:
        t, v = np.array(hd).T
        ax.plot(t, v)
        ax.set_yscale("log")
    ax.set_xlabel("time since the hub started (s)")
    ax.set_ylabel("/metrics.hd_mm (mm)")
    ax.grid(True, which="both", alpha=0.3)
    handles = [plt.Line2D([], [], marker="o", linestyle="", color=np.array(c) / 255, label=name)
               for name, c in STATE_COLORS.items()]
    ax.legend(handles=handles, title="state colours", fontsize=8, loc="upper right")
    fig.suptitle("The live view's channels as a client received them (drawn with matplotlib, not Foxglove); "
                 "hollow circles: targets, grey: FLS-tree, red: swarm-tree", fontsize=10)
    return save_png(fig, output, dpi=100)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("url", help="the live view, e.g. ws://127.0.0.1:8765")
    parser.add_argument("--seconds", type=float, default=40.0, help="how long to listen (default 40)")
    parser.add_argument("-o", "--output", type=Path, default=ROOT / "docs" / "img" / "live-view.png")
    args = parser.parse_args()
    latest, hd = capture(args.url, args.seconds)
    missing = [t for t in SCENE if t != fl.TOPIC_METRICS and t not in latest]
    if missing:
        print(f"live_view_picture: error: nothing received on {', '.join(missing)}", file=sys.stderr)
        return 1
    print(draw(latest, hd, args.output))
    return 0


if __name__ == "__main__":
    sys.exit(main())
