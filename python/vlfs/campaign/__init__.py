"""The parts of a Monte Carlo campaign (:func:`vlfs.montecarlo`): its plan
(:mod:`.plan`), the checkpoint store (:mod:`.store`), the execution on local
threads or Dask workers (:mod:`.execution`) and the assembly of the results
(:mod:`.assembly`)."""
