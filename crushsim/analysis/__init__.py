"""Post-processing of run files: strength measures, ensemble statistics, the analyze report,
the document of the studies and the comparison with the source study."""
