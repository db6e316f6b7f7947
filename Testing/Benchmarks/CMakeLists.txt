# Benchmarks (Google Benchmark) are added by their issues.
