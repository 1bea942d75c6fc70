"""Studies whose output feeds BENCHMARKS.md and the report: reproduce (Tables 4, 5), tradeoff, stability."""
