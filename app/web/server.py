"""The web planner: a viser server with one independent planner per browser.

``Planner`` owns the viser server and the thread pools for solving; every
browser that connects gets a ``ClientSession`` (``app.web.session``) with its
own ``PlannerState``, scene (``client.scene``) and panel (``client.gui``), so
two browsers never see or move each other's fingers.  Who may connect is
decided in ``app.web.security`` (Origin, Host, a token beyond loopback).
``graspless serve`` (``app.cli.serve``) runs one until Ctrl-C.
"""

from __future__ import annotations

import logging
import shutil
import socket
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import viser

from app.state.planner_state import PlannerState
from app.web.admission import CLOSE_FULL, FULL_TITLE, Admission, full_message, release_memory
from app.web.debounce import INPUT_DELAY
from app.web.security import Access, is_loopback, new_token, serve_options
from app.web.session import ClientSession
from app.web.uploads import UploadBudget
from app.web.viser_adapter import close_connection
from solver.io.scenario import ASSETS_DIR

log = logging.getLogger(__name__)

DEFAULT_SCENARIO = ASSETS_DIR / "scenarios" / "ex1-pinch.json"


class Planner:
    """The viser server of the planner.  ``Planner(path, port=0)`` for tests; ``stop()`` frees the port.

    ``workers = (n, m)``: n threads solve for every browser; a browser whose
    solves have become slow (``app.web.replan.SLOW_SOLVE_SECONDS``) moves to m
    threads of their own, so it cannot hold up the others.  Every browser's uploads go to
    its own folder inside ``upload_root`` (a temporary folder), deleted when
    the browser leaves; ``stop()`` deletes ``upload_root``.  ``admission``: the names
    a browser may use without a token beyond loopback, a fixed token, and the
    cap on browsers served at once (``app.web.admission``).
    """

    def __init__(
        self,
        scenario_path: Path | str = DEFAULT_SCENARIO,
        host: str = "127.0.0.1",
        port: int = 8080,
        *,
        workers: tuple[int, int] = (2, 1),
        verbose: bool = False,
        auth: bool | None = None,
        input_delay: float = INPUT_DELAY,
        admission: Admission | None = None,
    ) -> None:
        self.scenario_path = Path(scenario_path)
        #: seconds a typed number waits for the next keystroke before it is applied (app.web.debounce)
        self.input_delay = input_delay
        loopback = is_loopback(host)
        #: the token a browser needs (None: none needed): beyond loopback unless ``auth`` is False
        self.admission = admission = admission or Admission()
        needs_token = auth if auth is not None else not loopback
        self.token = (admission.token or new_token()) if needs_token else None
        names = {h.lower().rstrip(".") for h in (*admission.allowed_hosts, socket.gethostname()) if h}
        self.access = Access(self.token, loopback, allowed_hosts=frozenset(names))
        #: bytes of unfinished uploads of all browsers together (``app.web.uploads``)
        self.upload_budget = UploadBudget()
        PlannerState.from_file(self.scenario_path).close()  # raises ScenarioError before anything starts
        self.executor = ThreadPoolExecutor(max_workers=workers[0], thread_name_prefix="graspless-solve")
        self.slow_executor = ThreadPoolExecutor(max_workers=workers[1], thread_name_prefix="graspless-slow")
        #: ray casts of drag events (short jobs, kept apart from the solves)
        self.pointer_executor = ThreadPoolExecutor(max_workers=2, thread_name_prefix="graspless-pointer")
        #: the plan analysis after a drag ends (app.web.analysis_view): the bracket never holds up a solve
        self.analysis_executor = ThreadPoolExecutor(max_workers=1, thread_name_prefix="graspless-analysis")
        self.sessions: dict[int, ClientSession] = {}
        #: browsers admitted whose session is being built (they count against the cap)
        self._starting: set[int] = set()
        self._lock = threading.Condition()
        self._stopped = False
        self.upload_root = Path(tempfile.mkdtemp(prefix="graspless-planner-"))
        try:
            with serve_options(self.access, host):
                self.server = viser.ViserServer(host=host, port=port, label="graspless planner", verbose=verbose)
        except BaseException:
            shutil.rmtree(self.upload_root, ignore_errors=True)
            raise
        self.server.gui.configure_theme(control_width="large", show_share_button=False, brand_color=(31, 119, 180))
        self.server.on_client_connect(self._connect)
        self.server.on_client_disconnect(self._disconnect)

    @property
    def port(self) -> int:
        """The port the planner listens on."""
        return int(self.server.get_port())

    @property
    def url(self) -> str:
        """The planner's address for a browser (with the token, if one is needed)."""
        host = self.server.get_host()
        shown = "127.0.0.1" if host in ("0.0.0.0", "") else ("localhost" if host == "::" else host)
        if ":" in shown:
            shown = f"[{shown}]"
        query = f"?token={self.token}" if self.token is not None else ""
        return f"http://{shown}:{self.port}/{query}"

    def new_upload_dir(self, client_id: int) -> Path:
        """Make a fresh upload folder for one browser, inside ``upload_root``."""
        return Path(tempfile.mkdtemp(prefix=f"client-{client_id}-", dir=self.upload_root))

    def _connect(self, client: viser.ClientHandle) -> None:
        if self._stopped or client.client_id not in self.server.get_clients():
            return  # stopping, or the browser left before its session could start
        if not self._admit(client):
            return
        try:
            session = ClientSession(self, client)
        except Exception as exc:
            with self._lock:
                self._starting.discard(client.client_id)
            if self._stopped:
                return  # stopping: the upload folders are gone
            log.exception("could not start a session")
            try:
                client.add_notification("The planner could not start", str(exc), color="red")
            except Exception:
                pass
            return
        with self._lock:
            # The browser may have left (or the planner stopped) while its session was being built:
            # viser forgets a client before it runs the disconnect callbacks, so this check and
            # _disconnect never both miss it.
            self._starting.discard(client.client_id)
            gone = self._stopped or client.client_id not in self.server.get_clients()
            if not gone:
                self.sessions[client.client_id] = session
                self._lock.notify_all()
        if gone:
            session.close()

    def _admit(self, client: viser.ClientHandle) -> bool:
        """Reserve a place for a browser, or tell it the planner is full and close its connection."""
        cap = self.admission.max_sessions
        with self._lock:
            if len(self.sessions) + len(self._starting) < cap:
                self._starting.add(client.client_id)
                return True
        log.warning("refused a browser: %d browsers are served, the limit", cap)
        text = full_message(cap)
        try:
            client.add_notification(FULL_TITLE, text, color="red", auto_close_seconds=None)
            client.flush()
        except Exception:
            pass  # gone already
        close_connection(self.server, client.client_id, CLOSE_FULL, f"{FULL_TITLE}: at most {cap} browsers")
        return False

    def _disconnect(self, client: viser.ClientHandle) -> None:
        with self._lock:
            session = self.sessions.pop(client.client_id, None)
            self._starting.discard(client.client_id)
        if session is not None:
            session.close()
            if not self._stopped:
                self.analysis_executor.submit(release_memory)

    def wait_for_session(self, count: int = 1, timeout: float = 30.0) -> list[ClientSession]:
        """Block until ``count`` browsers are connected (tests)."""
        with self._lock:
            if not self._lock.wait_for(lambda: len(self.sessions) >= count, timeout):
                raise TimeoutError(f"{len(self.sessions)} of {count} browsers connected after {timeout} s")
            return list(self.sessions.values())

    def stop(self, timeout: float = 5.0) -> None:
        """Stop the server; wait up to ``timeout`` s in all for running solves; delete every upload folder."""
        with self._lock:
            if self._stopped:
                return
            self._stopped = True
            sessions = list(self.sessions.values())
            self.sessions.clear()
        deadline = time.monotonic() + timeout
        for s in sessions:
            s.begin_close()
        for s in sessions:
            s.finish_close(deadline - time.monotonic())
        self.server.stop()
        self.executor.shutdown(wait=False, cancel_futures=True)
        self.slow_executor.shutdown(wait=False, cancel_futures=True)
        self.pointer_executor.shutdown(wait=False, cancel_futures=True)
        self.analysis_executor.shutdown(wait=False, cancel_futures=True)
        shutil.rmtree(self.upload_root, ignore_errors=True)

    def __enter__(self) -> Planner:
        """Use the planner in a ``with`` block (stopped at its end)."""
        return self

    def __exit__(self, *exc: object) -> None:
        """Stop the planner."""
        self.stop()


__all__ = ["DEFAULT_SCENARIO", "Planner"]
