"""When an "auto" kernel is worth compiling: a cost model from measured compile and call times,
not a fixed number of calls.

Costs (CPU seconds):

- compiling a kernel costs C = COMPILE_SECONDS_PER_BYTE x (size of its serialized CasADi graph),
  measured on this project's kernels (gcc -O2 -march=native, x86-64): the slocum-like glide
  kernel, 356 kB serialized (94 kB of C), compiles in 0.74 s; the utp-tapered one, 1548 kB
  (352 kB of C), in 3.1 s, both 2.0-2.1 us per serialized byte;
- an interpreted call costs t_i, measured on the calls themselves (CPU time of the calling
  thread); a compiled call t_i / COMPILED_SPEEDUP (measured 6.5x to 16x on the kernels above;
  the bound used is below the lowest), so each compiled call saves
  s = t_i (1 - 1 / COMPILED_SPEEDUP).

Rule: start the compilation once the calls made so far would have repaid it, n s >= C, that
is after the break-even number of calls n* = C / s, expecting as many calls still to come as
were made (a job that has made n calls makes about n more). A job that stops before n* calls
never pays for a compiler; one that goes on pays at most its interpreted cost up to n* extra
(the ski-rental bound: at most twice the cost of the best choice made in hindsight). A library
already in the kernel cache costs nothing and is loaded at the first call.
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, field

import casadi as ca

COMPILE_SECONDS_PER_BYTE = 2.0e-6  # [CPU s per byte of Function.serialize()] measured, see above
COMPILED_SPEEDUP = 5.0  # [-] interpreted / compiled call time, below the measured 6.5-16


def compile_seconds(function: ca.Function, serialized: str | None = None) -> float:
    """Estimated compiler CPU time [s] of ``function`` (from the size of its serialized graph;
    ``serialized``: ``function.serialize()`` when the caller has it)."""
    return COMPILE_SECONDS_PER_BYTE * len(function.serialize() if serialized is None else serialized)


@dataclass
class CompileBudget:
    """The running account of one kernel's interpreted calls against the cost of compiling it:
    ``compile_cost`` [CPU s] (estimate), ``spent`` [CPU s] in ``calls`` interpreted calls so far
    (a batch of n columns counts n calls). Thread-safe."""

    compile_cost: float
    speedup: float = COMPILED_SPEEDUP
    spent: float = 0.0
    calls: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False, compare=False)

    def record(self, seconds: float, calls: int = 1) -> bool:
        """Add ``calls`` interpreted calls that took ``seconds`` [CPU s]; whether compiling pays
        now (the savings the calls so far would have made reach the compile cost)."""
        with self._lock:
            self.spent += max(seconds, 0.0)
            self.calls += calls
            return self.pays

    @property
    def savings(self) -> float:
        """CPU seconds the calls so far would have saved compiled."""
        return self.spent * (1.0 - 1.0 / self.speedup)

    @property
    def pays(self) -> bool:
        """Whether the calls so far would have repaid the compilation."""
        return self.savings >= self.compile_cost

    @property
    def break_even_calls(self) -> float | None:
        """Calls after which compiling pays, from the mean call time so far (None before any)."""
        if self.calls == 0 or self.spent <= 0.0:
            return None
        return self.compile_cost / (self.spent / self.calls * (1.0 - 1.0 / self.speedup))


__all__ = ["COMPILE_SECONDS_PER_BYTE", "COMPILED_SPEEDUP", "CompileBudget", "compile_seconds"]
