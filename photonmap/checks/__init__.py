"""The checks: a student's step graded function by function, shipped with the package.

``python -m photonmap check scatter my_scatter.py`` (from any folder, after a plain
``pip install``) grades the file a student wrote from ``python -m photonmap assignment
scatter``: one line for each function the assignment asks for, in the order of the marks,

    1B.1 roulette_probabilities: passed (3 checks)
    1B.3 survivor_power: FAILED: survivor power Phi rho / P: ... [check_survivor_power_is_phi_rho_over_p]
    1B.4 dielectric_bounce: not written yet

- One module here per step, named as the step's module (``checks/scatter.py`` grades
  ``photonmap/scatter.py``). Each check is a plain function of the module under test,
  ``def check_...(step):``, registered for exactly one mark by ``@grades("1B.3")``
  (:mod:`photonmap.checks.grading`). It fixes its own seeds, needs no pytest, and raises
  AssertionError with a message that states the property and the numbers.
- A check grades its function alone: it is handed a hybrid module (:mod:`photonmap.checks.
  runner`), the reference step whose marked function is the student's and whose other
  functions are the reference's, while the student's function sees the reference's
  versions of the step's other marked functions. A student who has written 1B.1 only
  sees 1B.1 graded and the rest "not written yet".
- ``pytest tests/test_scatter.py --impl scatter=my_scatter.py`` runs the same checks on
  the same hybrids (``tests/conftest.py``), so the instructor's run and the student's agree.
"""
