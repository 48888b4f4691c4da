"""Design tools of chapters 4-7: path-length criteria and grid searches for the sliding
surface coefficients (Tables 6.2, 7.1), gain bounds (6.17), (6.27), (6.29), (7.11),
Tables 4.1-4.2, and the design figures. The ``smc-design`` CLI is :mod:`guidance.design.cli`.
"""
from . import gains, lateral, longitudinal, tables  # noqa: F401
