# Benchmarks: whole-program scripts (bench/run.sh) and the OpenVDB baseline program.
