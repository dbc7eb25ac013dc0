"""The objective evaluation (Section VI-A/B).

cca.py (first canonical correlation), metrics.py (the paper's five CCA metrics and the Original
row), splits.py (the seeded 75/25 split), experiments.py (cached tasks on a process pool or Dask),
tables.py (Tables I-III), fig6.py (the state-count sweep), report.py (labelled CSV/JSON/Markdown),
paper.py (the published numbers), cli.py (``python -m synthesis evaluate ...``).
"""
