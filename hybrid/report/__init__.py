"""What a person or another tool reads: report.exr, metrics.json, PNG previews, index.html, Pareto fronts, recommendations."""
