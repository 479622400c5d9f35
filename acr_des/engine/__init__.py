"""The SimPy process layer: one replicate as processes over the pure core.

Layer rule: an engine module imports SimPy, :mod:`acr_des.core`, :mod:`acr_des.policies`,
:mod:`acr_des.params` and other engine modules; nothing above it (``experiment``, ``sweep``,
``study``, ``view``, ``cli``) and nothing of ``analysis`` or ``plots``. ``model`` wires one
replicate (``Model(params, seed)`` builds, ``start()`` schedules, ``run(until)`` runs), ``world``
is the state every robot reads, ``robot`` is the FSM process, ``physics`` moves bodies (nudges,
pushes, squeezes, lane changes), ``failures`` turns active robots into faulty bodies,
``recorders`` samples trajectories and maps, ``records`` holds the record types and their
documented columns, ``gc_tuning`` the garbage collector's threshold during a run.

May import: ``simpy``, ``numpy``, ``pandas``, ``acr_des.core``, ``acr_des.policies``,
``acr_des.params``, ``acr_des.engines`` (and the standard library).
"""
