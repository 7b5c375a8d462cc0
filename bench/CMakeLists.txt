# Benchmarks: fixed sizes, ratios against a baseline measured in the same run.
