"""Fault-injecting test plugins: a step that never returns, a method that ends its own process
with ``os._exit`` or a segmentation fault, and a method that fails (a result, not an error)."""

import ctypes
import os
import time

import numpy as np

from redbench import Method, MethodFailure, Param


class _Still(Method):
    """Stays at q0 until step ``at``."""

    params = (Param("at", int, 2, "", "the step at which the fault happens", low=1),)

    def reset(self, problem, q0):
        self.q, self.k = np.array(q0, float), 0

    def step(self, target, t, dt):
        self.k += 1
        if self.k == self.p["at"]:
            self.fault()
        return self.q.copy()

    def fault(self):
        raise NotImplementedError


class Hangs(_Still):
    name = "hangs"

    def fault(self):
        time.sleep(3600)


class Exits(_Still):
    name = "exits"

    def fault(self):
        os._exit(3)


class Segfaults(_Still):
    name = "segfaults"

    def fault(self):
        ctypes.string_at(0)  # reads address 0: SIGSEGV


class Fails(_Still):
    name = "fails"

    def fault(self):
        raise MethodFailure("no configuration at this step (by design)")


class HangsInReset(_Still):
    """Never gets to its first step: the soft check between steps cannot fire, the hard one must."""

    name = "hangs-in-reset"

    def reset(self, problem, q0):
        time.sleep(3600)


class Gated(_Still):
    """A barrier for the Ctrl-C tests: a cell's own run (from the scene's q0, not its perturbation probe's)
    takes the next numbered token in the folder ``$REDBENCH_TEST_GATE`` (an exclusive create, so workers in other
    processes count together); the first ``open`` cells run as :class:`_Still`, and every later one waits for an
    hour. So exactly ``open`` cells finish, whatever the order or the number of workers."""

    name = "gated"
    params = (*_Still.params, Param("open", int, 2, "", "cells that pass the gate", low=0),
              Param("label", int, 0, "", "tells cells apart"))

    def reset(self, problem, q0):
        super().reset(problem, q0)
        if not np.array_equal(q0, problem.scene.q0):
            return  # the perturbation probe of a cell that passed
        folder = os.environ["REDBENCH_TEST_GATE"]
        token = 0
        while True:
            try:
                os.close(os.open(os.path.join(folder, str(token)), os.O_CREAT | os.O_EXCL))
                break
            except FileExistsError:
                token += 1
        if token >= self.p["open"]:
            time.sleep(3600)

    def fault(self):
        pass
