"""Collecting coopadapt's notices in tests (shared by conftest.py and the test over every arm)."""

from __future__ import annotations

import logging


class NoticeLog(logging.Handler):
    """Collects coopadapt's notices (INFO and up), whatever the CLI did to its logger."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.messages: list[str] = []

    def emit(self, record):
        self.messages.append(record.getMessage())

    @property
    def text(self) -> str:
        """All messages, one a line."""
        return "\n".join(self.messages)
