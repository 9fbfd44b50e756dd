"""A stand-in for the decision system's episode-log API, for tests of the episode watch without a diagram."""

from __future__ import annotations


class LogOnlyDecision:
    """The decision system's log API (``log``, ``end_episode``), its context ignored; ``log`` is the episode
    log to serve (default: a fresh :class:`~wrt_drake.systems.decision.EpisodeLog`)."""

    def __init__(self, log=None):
        from wrt_drake.systems.decision import EpisodeLog
        self._log = EpisodeLog() if log is None else log

    def GetMyMutableContextFromRoot(self, root_context):
        return None

    def log(self, context):
        return self._log

    def end_episode(self, context, status, reason=""):
        self._log.done, self._log.status, self._log.reason = True, status, reason
