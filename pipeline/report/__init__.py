"""Inspection and reports: rerun recordings, the paper's figures and the report page (docs/inspection.md)."""
