"""`radarmap report`: every mapping algorithm on every evaluation case, one
table (run.py); the cases as data (cases.py), mapping and scores (scoring.py),
the real-radar halves comparison (oxford.py), the claims checked (claims.py)."""

from radarmap.pipeline.report.cases import FULL, QUICK, Budget, Case, CaseDef, case_table  # noqa: F401
from radarmap.pipeline.report.claims import CLAIMS, claims_markdown  # noqa: F401
from radarmap.pipeline.report.run import run_report  # noqa: F401
from radarmap.pipeline.report.scoring import algorithms, build_map, score_case  # noqa: F401
