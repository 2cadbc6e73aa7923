"""ncskit.simulation: the networked loop, baselines, Monte Carlo and UUB validation.

One concept per module:

- ``networked``: ``simulate`` / ``simulate_scenario`` -> ``Trajectory`` (exact shift-register delays,
  zero-order hold), ``tracking_metrics``;
- ``compiled``: the same loop as gcc-compiled C (CasADi-generated loop step driven by a C loop,
  cached by design hash);
- ``scenario``: seeded scenarios and disturbance profiles (sine, step, band-limited random);
- ``baselines``: every baseline of one design on one scenario (the delay-free ideal and the
  registered baseline predictor kinds);
- ``crosscheck``: CVODES (``casadi.integrator``) against the RK4-stepped plant;
- ``monte_carlo``: runs over initial states and disturbances via CasADi ``map`` with threads;
- ``validation``: a Certificate's radii and Lyapunov decay checked on trajectories;
- ``report``: ``validation_step(design)``, the validation as one call (demo and CLI);
- ``plots``: PNG/PDF figures.
"""
