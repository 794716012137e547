"""Open a run's newest Rerun recording in the viewer.

    python launch/view.py RUN_DIR_OR_FILE.rrd            # native viewer
    python launch/view.py RUN_DIR --web [--port 9090]    # web viewer on http://127.0.0.1:PORT

A run directory opens the newest .rrd under RUN_DIR/rollouts/ (or, without a rollouts/
folder, the newest .rrd under RUN_DIR). The file is checked with `rerun rrd verify` first.
Both viewers listen on 127.0.0.1 only unless --bind says otherwise; the web viewer's
recording streams over gRPC on --grpc-port (default 9876). Stop it with Ctrl-C.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from torchrl_nav.errors import OneLineArgumentParser
from torchrl_nav.logging.rerun import (
    RrdNotFoundError,
    find_newest_rrd,
    free_port,
    reachable_address,
    verify_rrd,
    viewer_command,
    web_viewer_url,
)

LOOPBACK = ("127.0.0.1", "::1", "localhost")


def main(argv: list[str] | None = None) -> int:
    parser = OneLineArgumentParser(description="Open the newest .rrd of a run in the Rerun viewer.")
    parser.add_argument("target", help="a run directory (its rollouts/ is searched) or an .rrd file")
    parser.add_argument("--web", action="store_true", help="serve the web viewer on 127.0.0.1 instead")
    parser.add_argument("--port", type=int, default=9090, help="web viewer port (with --web)")
    parser.add_argument("--grpc-port", type=int, default=9876, help="the viewer's gRPC port")
    parser.add_argument(
        "--bind",
        default="127.0.0.1",
        help="the address the viewer listens on (default: this machine only; 0.0.0.0 serves every interface)",
    )
    args = parser.parse_args(argv)
    for flag, port in (("--port", args.port), ("--grpc-port", args.grpc_port)):
        if not 0 <= port <= 65535:
            print(f"error: {flag}={port} is not allowed: a port is 0 (any free one) to 65535.", file=sys.stderr)
            return 2
    try:
        rrd = find_newest_rrd(args.target)
        # port 0 means any free port: pick it here, so that the address printed is the one served
        args.port = args.port or free_port(args.bind)
        args.grpc_port = args.grpc_port or free_port(args.bind)
        cmd = viewer_command(rrd, web=args.web, port=args.port, grpc_port=args.grpc_port, bind=args.bind)
    except RrdNotFoundError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:
        print(f"error: --bind={args.bind!r} is not allowed: no port can be opened there ({err}).", file=sys.stderr)
        return 2
    problem = verify_rrd(rrd)
    if problem is not None:  # never serve a damaged recording as if it were whole
        print(f"error: {rrd} is not a readable Rerun recording ({problem}); nothing was opened", file=sys.stderr)
        return 2
    print(f"opening {rrd}", flush=True)
    host = reachable_address(args.bind)
    if args.bind not in LOOPBACK:
        print(
            f"warning: the viewer listens on {args.bind} (reached at {host}): anyone who can reach this machine "
            "can open the recording",
            file=sys.stderr,
            flush=True,
        )
    if args.web:
        print(f"web viewer: {web_viewer_url(args.port, args.grpc_port, host)}", flush=True)
    else:
        print(f"viewer's gRPC server: {host}:{args.grpc_port}", flush=True)
    # the venv's `rerun` is a Python wrapper around the viewer binary: run both in their own
    # process group, so that Ctrl-C or a SIGTERM to this script (`kill PID`) stops the two
    viewer = subprocess.Popen(cmd, start_new_session=True)

    def stop(*_):
        try:
            os.killpg(viewer.pid, signal.SIGTERM)
        except ProcessLookupError:
            pass

    signal.signal(signal.SIGTERM, stop)
    try:
        return viewer.wait()
    except KeyboardInterrupt:
        stop()
        viewer.wait()
        return 0


if __name__ == "__main__":
    sys.exit(main())
