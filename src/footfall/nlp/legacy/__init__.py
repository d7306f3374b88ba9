"""The Drake/SNOPT formulation that footfall used before its CasADi NLP.

Kept only so that ``benchmarks/bench_nlp.py`` can measure the new
formulation against it in the same run (issue 16); removed once that ratio is
recorded in the README. Nothing else imports it.
"""
