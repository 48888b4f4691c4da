"""Validation of the YAK-54 JSBSim model against the thesis's Appendix A and B.

Four checks, each a module: :mod:`.coefficients` (aerodynamic coefficients),
:mod:`.trim` (full trim 25-40 m/s against a hand solution), :mod:`.modes`
(FGLinearization against an independent derivative model and Appendix B), :mod:`.servo`
(the HS-5645MG chain against the Appendix A servo model). :mod:`.report` and :mod:`.cli`
(``yak54-validate``) print them and write ``docs/validation/report.md``.
"""
