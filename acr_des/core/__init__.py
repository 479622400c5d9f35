"""The pure core: lattice, contact map, faulty-body geometry, site, random streams, states.

Layer rule: a core module imports NumPy, the standard library, :mod:`acr_des.errors`,
:mod:`acr_des.params` and other core modules, never SimPy, the engine, the policies or anything
above them (tests/test_layers.py checks it). Everything here is a function or a plain object
that can be tested on its own: ``tunnel`` (two-lane occupancy), ``contact_map`` (map, decay,
R_c), ``geometry`` (a body's footprint on numbers and the one placement check), ``fault`` (a
faulty body on the lattice and the one contact rule that moves it), ``site``
(one Bore per tunnel, the tunnel choice, the probability step), ``rng`` (named, buffered
streams from one SeedSequence) and ``states`` (the robot's FSM states). This file imports
nothing, so that ``acr_des.params`` and the policies can import a core module without a cycle
(``tunnel`` and ``geometry`` import nothing above them, so the parameters can check where the
bodies stand with the core's own arithmetic).
"""
