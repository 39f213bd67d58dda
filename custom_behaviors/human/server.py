"""The scoring page's HTTP server: FastAPI on uvicorn, in a thread of the training process.

Every route is `async`, so all of them run on the server's one event-loop thread: the SQLite
connection the page writes with is used by that thread only. Static files come from page/
(no build step, nothing from a CDN: the page works offline). Bound to 127.0.0.1 unless
--host says otherwise; an exposed page requires the token printed at start, as `?token=` on
the page's address (the page then sends it with every request).
"""

from __future__ import annotations

import hmac
import json
import re
import secrets
import socket
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.responses import FileResponse, JSONResponse, Response

from custom_behaviors.errors import UserError, is_disk_full
from custom_behaviors.human.options import PageOptions
from custom_behaviors.human.state import PageError, PageState

PAGE_FILES = Path(__file__).parent / "page"
STATIC = {"app.js": "text/javascript", "style.css": "text/css"}
VIDEO_NAME = re.compile(r"(traj_\d+|eval_\d+_\d+)\.mp4")


def make_app(state: PageState, token: str | None) -> FastAPI:
    """The FastAPI app for one run's page; `token` None: no token asked (loopback)."""
    app = FastAPI(title="custom-behaviors scoring page", docs_url=None, redoc_url=None)

    @app.middleware("http")
    async def require_token(request: Request, call_next: Any) -> Any:
        if token is not None:
            given = request.headers.get("x-token") or request.query_params.get("token") or ""
            if not hmac.compare_digest(given.encode(), token.encode()):
                return JSONResponse(
                    {
                        "error": "this page needs the token printed when training started: "
                        "open the full address, with ?token=..."
                    },
                    status_code=401,
                )
        return await call_next(request)

    def refused(error: PageError) -> JSONResponse:
        return JSONResponse({"error": error.message}, status_code=error.status)

    async def body_of(request: Request) -> Any:
        try:
            return json.loads(await request.body())
        except ValueError as error:
            raise PageError(400, f"the request is not JSON: {error}") from None

    @app.get("/")
    async def index() -> Response:
        return FileResponse(PAGE_FILES / "index.html", media_type="text/html")

    @app.get("/page/{name}")
    async def static(name: str) -> Response:
        if name not in STATIC:
            return JSONResponse({"error": f"no page file {name!r}"}, status_code=404)
        return FileResponse(PAGE_FILES / name, media_type=STATIC[name])

    @app.get("/videos/{name}")
    async def video(name: str) -> Response:
        path = state.renderer.folder / name
        if not VIDEO_NAME.fullmatch(name) or not path.is_file():
            return JSONResponse({"error": f"no video {name!r} (yet)"}, status_code=404)
        return FileResponse(path, media_type="video/mp4")

    @app.get("/api/state")
    async def snapshot() -> Response:
        return JSONResponse(state.snapshot())

    def answering(action: Callable[[dict[str, Any]], dict[str, Any]]) -> Any:
        async def answer(request: Request) -> Response:
            try:
                body = await body_of(request)
                if not isinstance(body, dict):
                    raise PageError(422, f"send a JSON object, got {body!r}")
                return JSONResponse(action(body))
            except PageError as error:
                return refused(error)
            except Exception as error:
                if not is_disk_full(error):
                    raise
                # SQLite commits an answer or nothing: say it was not kept, so it is sent again.
                return refused(
                    PageError(
                        507,
                        f"the disk is full ({error}): this answer was not saved; "
                        "free some space and send it again",
                    )
                )

        return answer

    app.add_api_route("/api/score", answering(state.submit), methods=["POST"])
    app.add_api_route("/api/revise", answering(state.revise), methods=["POST"])
    app.add_api_route("/api/stage2", answering(lambda body: state.switch_stage()), methods=["POST"])
    return app


class PageServer:
    """uvicorn serving `make_app` from a daemon thread; `url` is what to open."""

    def __init__(self, state: PageState, options: PageOptions) -> None:
        import uvicorn

        self.token = secrets.token_urlsafe(16) if options.exposed else None
        family = socket.AF_INET6 if ":" in options.host else socket.AF_INET
        self._socket = socket.socket(family, socket.SOCK_STREAM)
        self._socket.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._socket.bind((options.host, options.port))
        except (OSError, OverflowError) as error:
            self._socket.close()
            raise UserError(
                f"the scoring page cannot listen on {options.host}:{options.port} ({error}); "
                "give another --port (0 picks a free one) or --host"
            ) from None
        self._socket.listen(64)
        self.port = self._socket.getsockname()[1]
        # Listening on every address: name this machine, as others will reach it.
        shown = socket.gethostname() if options.host in ("0.0.0.0", "::") else options.host
        shown = f"[{shown}]" if ":" in shown else shown
        query = f"/?token={self.token}" if self.token else "/"
        self.url = f"http://{shown}:{self.port}{query}"
        config = uvicorn.Config(
            make_app(state, self.token), log_level="warning", access_log=False, lifespan="off"
        )
        self._server = uvicorn.Server(config)
        self._thread = threading.Thread(
            target=self._server.run,
            kwargs={"sockets": [self._socket]},
            name="scoring-page",
            daemon=True,
        )

    def start(self, timeout: float = 30.0) -> None:
        self._thread.start()
        deadline = time.monotonic() + timeout
        while not self._server.started:
            if not self._thread.is_alive() or time.monotonic() > deadline:
                raise UserError(f"the scoring page's server did not start on port {self.port}")
            time.sleep(0.02)

    def stop(self) -> None:
        self._server.should_exit = True
        self._thread.join(timeout=5.0)
        self._socket.close()
