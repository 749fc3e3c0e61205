"""The step: every grain through one time step, in index order, as small
kernels over the records of :mod:`bedsim.core.records`.

- :mod:`~bedsim.core.step.forces`: the one force entry point (drag, wake,
  weight) and the constrained acceleration;
- :mod:`~bedsim.core.step.integrate`: RK4 over one leg, projection onto the
  supports, exact path points;
- :mod:`~bedsim.core.step.supports`: contacts that can carry a grain, the
  choice of supports;
- :mod:`~bedsim.core.step.rest`: the resting verdict, its cached thresholds,
  the start of motion and coming to rest;
- :mod:`~bedsim.core.step.invalidate`: dropping cached verdicts a move changes;
- :mod:`~bedsim.core.step.events`: the collision search, contact loss and the
  exact contact state inside a leg;
- :mod:`~bedsim.core.step.impacts`: the response to an impact;
- :mod:`~bedsim.core.step.grain`: the per-grain event loop;
- :mod:`~bedsim.core.step.loop`: the step loop and the initial classification;
- :mod:`~bedsim.core.step.diagnostics`: counters and the hiding sample.
"""
