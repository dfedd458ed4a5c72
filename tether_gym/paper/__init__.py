"""The reproduction of Doyle & Vorachek's tethered-balloon study on the tether_gym physics.

* :mod:`.cases`: the stated choices (rates, winds, holds, load rules) and the cases;
* :mod:`.runner`: runs the cases in batches of the simulator (:func:`.runner.run_study`);
* :mod:`.metrics`: summary numbers of one run (paper units);
* :mod:`.convergence`: static N-link equilibria against the continuous cable;
* :mod:`.branches`: every branch of static equilibria against deployed length;
* :mod:`.study`: what the findings are computed from, seen through either chain model;
* :mod:`.findings`: one function per finding of the paper, each with a computed verdict (from
  the converged model, N = 20; the paper's N = 3 model beside it), collected from
  :mod:`.finding_links` (1), :mod:`.finding_winds` (2, 3), :mod:`.finding_rates` (4, 5),
  :mod:`.finding_helium` (6) and :mod:`.finding_retrieval` (7), with what they share in
  :mod:`.finding_common`;
* :mod:`.figures`: the figures (matplotlib imported only when one is drawn);
* :mod:`.report`: report.json and REPORT.md (:func:`.report.reproduce`).

``scripts/reproduce_paper.py`` is the command line. Importing this package (or
``tether_gym``) does not import matplotlib.
"""
