"""What a run catches while it flies: Ctrl-C / SIGTERM and MuJoCo's warnings."""
from __future__ import annotations

import signal
import threading
from types import FrameType

import mujoco


class RunGuard:
    """For the duration of a ``with`` block: Ctrl-C and SIGTERM become a
    stop request (``stop_request``, the signal's name) that the run honours
    at its next check, never in the middle of a log write (a second Ctrl-C
    stops at once); MuJoCo's warnings (an unstable step) go into
    ``last_warning`` instead of stderr. Both are process-global, so they
    are caught on the main thread only (a run in another thread keeps the
    process's handlers)."""

    def __init__(self) -> None:
        self.stop_request: str | None = None
        self.last_warning: str | None = None
        self._handlers: dict = {}
        self._warn = None

    def __enter__(self) -> RunGuard:
        self._main = threading.current_thread() is threading.main_thread()
        if self._main:
            self._warn = mujoco.get_mju_user_warning()
            mujoco.set_mju_user_warning(self._keep)
            for sig in (signal.SIGINT, signal.SIGTERM):
                self._handlers[sig] = signal.signal(sig, self._request_stop)
        return self

    def __exit__(self, *exc: object) -> bool:
        if self._main:
            mujoco.set_mju_user_warning(self._warn)
        for sig, old in self._handlers.items():
            signal.signal(sig, old)
        self._handlers = {}
        return False

    def _keep(self, message: str) -> None:
        self.last_warning = str(message).strip()

    def _request_stop(self, signum: int, frame: FrameType | None) -> None:
        if self.stop_request is not None and signum == signal.SIGINT:
            raise KeyboardInterrupt
        self.stop_request = signal.Signals(signum).name
