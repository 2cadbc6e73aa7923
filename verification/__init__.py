"""ncskit.verification: cvxpy certificates of the proof conditions."""
