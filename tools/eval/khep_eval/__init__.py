"""khep-eval: seeded khepd + khep-sim mission trials and their metrics.

metrics  pure functions: TUM tracks, time alignment, ATE, convergence,
         nest error, occupancy-grid scores
mapio    worlds and map_server maps, as khep-sim's loader reads them (JSON)
runs     one seed's run folder -> metrics; totals over seeds
report   report.json, report.md, the compare table
plots    matplotlib (Agg) PNGs
cli      the command line, the parallel runner and its progress bar
soak     khep-eval --soak: one long mission sampled, its log checked and replayed
faults   tools/eval/fault-table: each fault of issue 18 made, one row each
"""
