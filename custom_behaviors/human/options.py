"""Where the scoring page listens: the train command's --host, --port and --no-browser.

The teacher is built by name (`--teacher human`) with no arguments, so these flags reach it
through `PAGE`, set by the train command's handler before training starts.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from dataclasses import dataclass

LOOPBACK = ("127.0.0.1", "localhost", "::1")
DEFAULT_PORT = 8765


@dataclass
class PageOptions:
    host: str = "127.0.0.1"  # loopback only, unless --host says otherwise
    port: int = DEFAULT_PORT  # 0: any free port (tests)
    open_browser: bool = True  # only where a display is present, and never under CI

    @property
    def exposed(self) -> bool:
        """Reachable from other machines: the page then asks for a token printed at start."""
        return self.host not in LOOPBACK


PAGE = PageOptions()


def add_page_flags(train: argparse.ArgumentParser) -> None:
    """Add the page's flags to the train command; call after its handler is set."""
    group = train.add_argument_group("the scoring page (--teacher human)")
    group.add_argument(
        "--host",
        default=None,
        help="address the page listens on (default 127.0.0.1, this machine only); another "
        "address, e.g. 0.0.0.0, exposes it and then requires a token printed at start",
    )
    group.add_argument(
        "--port", type=int, default=None, help=f"the page's port (default {DEFAULT_PORT})"
    )
    group.add_argument(
        "--no-browser", action="store_true", help="do not open a browser on the page"
    )
    handler: Callable[[argparse.Namespace], int] = train.get_default("handler")

    def with_page_options(args: argparse.Namespace) -> int:
        PAGE.host = args.host or "127.0.0.1"
        PAGE.port = DEFAULT_PORT if args.port is None else args.port
        PAGE.open_browser = not args.no_browser
        return handler(args)

    train.set_defaults(handler=with_page_options)
