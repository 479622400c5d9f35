"""The live app (``acr-des app``): pick a trial, run it, watch it; compare two policies as replicates finish.

A top layer like the command line: it may import the parameters and the policies' registry,
``run_replicate``, the analysis, the palette of the plots and the view, and nothing imports it
but ``acr_des.cli``. It needs the optional ``[app]`` extra (Panel), imported only when the
app is built. ``live`` holds the page: tab 1 runs one trial and shows the browser player of ``acr-des animate``
(with Baseline's cumulative pellets for the same seed and the R_c strip), tab 2 runs N
replicates of two policies under common random numbers and shows the paired difference and
the ratio with their 95% intervals after every pair (its numbers and words: ``comparing``).
``hosts`` decides which Host names the server answers to.

May import: ``numpy``, ``pandas``, ``matplotlib``, ``panel``, ``tornado`` (Panel's server: the
Host check sits in front of its routes), ``acr_des.analysis``, ``acr_des.errors``,
``acr_des.experiment``, ``acr_des.params``, ``acr_des.plots``, ``acr_des.policies``,
``acr_des.seeds``, ``acr_des.view`` (and the standard library).
"""
