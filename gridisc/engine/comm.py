"""The communicator: every global reduction of a step goes through it."""


class SerialComm:
    """The communicator of a run on one process. Every global reduction of a step goes
    through it (the time step, the indirect term's sums, the history totals), so a radial
    domain decomposition can replace it without touching the operators."""
    size = 1
    rank = 0

    def sum(self, x: float) -> float:
        return x

    def max(self, x: float) -> float:
        return x

    def min(self, x: float) -> float:
        return x
