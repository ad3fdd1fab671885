"""Post-processing of run files: measures (grading, strength) and the analyze report."""
